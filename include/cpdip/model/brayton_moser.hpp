#pragma once
/// @file
/// The power-based (Brayton-Moser) form of the CPDIP, derived from the
/// Euler-Lagrange model (docs/brayton-moser.md has the derivation).
///
/// **Variables.** Currents \f$i = \dot q = [\dot x, \dot\theta_1,
/// \dot\theta_2]\f$ (the inductor currents i_L1..i_L3 of Table 3). The
/// potential \f$V = K_1\cos\theta_1 + K_2\cos(\theta_1+\theta_2)\f$ is a sum of
/// one-port "capacitor" energies in the charges
/// \f[ q_\sigma = T q = [x,\ \theta_1,\ \theta_1+\theta_2], \qquad
///     T = \begin{bmatrix}1&0&0\\0&1&0\\0&1&1\end{bmatrix}, \f]
/// the cart's capacitor being virtual (eqs 10-11, capacitance C1, energy
/// \f$x^2/2C_1\f$). The capacitor voltages are the gradients of those energies:
/// \f[ v_\sigma = [\,x/C_1,\ -K_1\sin\theta_1,\ -K_2\sin(\theta_1+\theta_2)\,], \f]
/// inverted by \f$q_{\sigma j} = \arcsin(-v_{\sigma j}/K_j)\f$ (eq 13) on the
/// domain \f$|\theta_1| < \pi/2\f$, \f$|\theta_1+\theta_2| < \pi/2\f$. The
/// incremental capacitances are
/// \f[ C(v) = \mathrm{diag}\Big(C_1,\ \frac{-1}{\sqrt{K_1^2-v_{\sigma1}^2}},
///     \ \frac{-1}{\sqrt{K_2^2-v_{\sigma2}^2}}\Big) \f]
/// (eq 14 with the sign that docs/paper.md erratum 5 restores: negative, an active
/// element, on the whole domain around the upright position).
///
/// **Mixed potential** (the source, the content of the resistors, and the
/// current-voltage coupling):
/// \f[ P(i, v_\sigma) = E\, i_1 - \tfrac12 i^T D\, i - i^T T^T v_\sigma. \f]
///
/// **BM equations** (eq 15): \f$-Q(i,v_\sigma)\,\dot z = \nabla P\f$, z = [i, v_sigma],
/// \f[ Q = \begin{bmatrix} -\tilde D(v_\sigma) & -(\bar D - \hat D)\,T^{-1} C(v_\sigma)
///     \\ 0 & C(v_\sigma) \end{bmatrix} \f]
/// (eq 16's block pattern), with \f$\tilde D = M(q(v_\sigma))\f$, \f$\bar
/// D(i, v_\sigma)\f$ the matrix whose column k is \f$(\partial M/\partial q_k)\,
/// i\f$ (so \f$\bar D\dot q = \dot M i\f$) and \f$\hat D = \tfrac12 \bar D^T\f$
/// (so \f$\hat D \dot q = \tfrac12 \partial_q(i^T M i)\f$ at \f$\dot q = i\f$).
/// The first block row is Lagrange's equation, its Coriolis forces \f$(\bar D
/// - \hat D)\dot q\f$ written through \f$\dot q = T^{-1} C(v_\sigma)\dot
/// v_\sigma\f$; the second is \f$C(v_\sigma)\dot v_\sigma = \dot q_\sigma = T
/// i\f$. docs/brayton-moser.md lists where this departs from eqs 16-17.
///
/// The virtual capacitor pushes the cart with \f$-x/C_1\f$; in the limit
/// \f$C_1 \to \infty\f$ (eq 11) the BM motion is the Euler-Lagrange motion.
/// For any finite C1 it equals exactly the Euler-Lagrange motion under the
/// force \f$E - x/C_1\f$.

#include "cpdip/core/error.hpp"
#include "cpdip/core/types.hpp"
#include "cpdip/model/euler_lagrange.hpp"

namespace cpdip {

/// A mechanical state outside the domain where the BM variables exist.
class BmDomainError : public InputError {
 public:
  using InputError::InputError;
};

/// The BM state: inductor currents and capacitor voltages.
struct BmState {
  Vector3 i = Vector3::Zero();  ///< [i_L1, i_L2, i_L3] = [xd, th1d, th2d], m/s and rad/s
  Vector3 v =
      Vector3::Zero();  ///< [v_C1, v_C2, v_C3]: x/C1 (V), -K1 sin th1, -K2 sin(th1+th2) (N m)
};

/// The Brayton-Moser model of one rig. Immutable; all methods const.
class BraytonMoserModel {
 public:
  /// Validates the rig; C1 is the rig's circuit.virtual_capacitance.
  explicit BraytonMoserModel(const Rig& rig);

  const EulerLagrangeModel& mechanics() const { return el_; }
  double virtual_capacitance() const { return c1_; }
  /// The potential constants K1 = g (m1 l1 + m2 Lp1), K2 = g m2 l2 (N m).
  double k1() const { return k1_; }
  double k2() const { return k2_; }
  /// T of q_sigma = T q.
  static Matrix3 ChargeMap();

  /// (q, qd) -> (i, v_sigma). Throws BmDomainError (naming the angle and the
  /// bound) where |th1| or |th1 + th2| is pi/2 or more, or x is not finite.
  BmState FromMechanical(const State& x) const;
  /// (i, v_sigma) -> (q, qd). Throws BmDomainError where |v_sigma j| >= K_j.
  State ToMechanical(const BmState& z) const;

  /// C(v_sigma), the incremental capacitances (diagonal), F.
  Vector3 Capacitances(const Vector3& v) const;
  /// P(i, v_sigma) for source voltage E (W).
  double MixedPotential(const BmState& z, double source_e) const;
  /// [dP/di; dP/dv_sigma].
  Vector6 MixedPotentialGradient(const BmState& z, double source_e) const;
  /// Q(i, v_sigma) of eq 15-16 in the sign convention above.
  Matrix6 Q(const BmState& z) const;
  /// dz/dt = [di/dt; dv_sigma/dt], solving -Q dz/dt = grad P.
  BmState Derivative(const BmState& z, double source_e) const;
  /// The state derivative in mechanical coordinates, computed through the BM
  /// equations: map x to (i, v_sigma), solve, map back [qd, di/dt].
  State MechanicalDerivative(const State& x, double force_n) const;

 private:
  Vector3 Configuration(const Vector3& v) const;  // q(v_sigma), domain-checked

  EulerLagrangeModel el_;
  double c1_, k1_, k2_;
  Matrix3 damping_;
};

}  // namespace cpdip
