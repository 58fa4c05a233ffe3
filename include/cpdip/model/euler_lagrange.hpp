#pragma once
/// @file
/// The Euler-Lagrange model of the cart-pole double inverted pendulum.
///
/// Coordinates q = [x, th1, th2]: x the cart position (m, positive right), th1
/// the bottom link from the upward vertical (rad, counter-clockwise positive),
/// th2 the top link relative to the bottom link (rad, CCW positive). State
/// x = [q, qd]. Input: the horizontal force F on the cart (N).
///
/// With \f$s_1 = \sin\theta_1\f$, \f$c_1 = \cos\theta_1\f$, \f$s_{12} =
/// \sin(\theta_1+\theta_2)\f$ and so on, the centres of mass are at
/// \f[ p_1 = (x - l_1 s_1,\ l_1 c_1), \qquad
///     p_2 = (x - L_{p1} s_1 - l_2 s_{12},\ L_{p1} c_1 + l_2 c_{12}). \f]
/// Kinetic energy \f$T = \tfrac12 \dot q^T M(q) \dot q\f$ (each link carries
/// its inertia \f$I_i\f$ about its centre of mass, docs/paper.md erratum 3) and
/// potential energy (erratum 1: th2 relative)
/// \f[ V(q) = K_1 c_1 + K_2 c_{12}, \quad K_1 = g(m_1 l_1 + m_2 L_{p1}),
///     \quad K_2 = g m_2 l_2. \f]
/// Writing \f$a = m_1 l_1 + m_2 L_{p1}\f$, \f$b = m_2 l_2\f$,
/// \f$c = m_2 L_{p1} l_2\f$, \f$J_2 = m_2 l_2^2 + I_2\f$ and
/// \f$J_{12} = m_1 l_1^2 + I_1 + m_2(L_{p1}^2 + l_2^2) + I_2\f$:
/// \f[ M(q) = \begin{bmatrix}
///       m_0+m_1+m_2 & -(a c_1 + b c_{12}) & -b c_{12}
///       \\ \cdot & J_{12} + 2 c\, c_2 & J_2 + c\, c_2
///       \\ \cdot & \cdot & J_2 \end{bmatrix} \f]
/// (the paper's eq 7 when \f$I_1 = I_2 = 0\f$). The equations of motion are
/// \f[ M(q)\ddot q + C(q,\dot q)\dot q + G(q) = e_1 F - D\dot q, \f]
/// with the Coriolis and centrifugal forces
/// \f[ C(q,\dot q)\dot q = \begin{bmatrix}
///       a s_1 \dot\theta_1^2 + b s_{12}(\dot\theta_1+\dot\theta_2)^2
///       \\ -c\, s_2 (2\dot\theta_1\dot\theta_2 + \dot\theta_2^2)
///       \\ c\, s_2 \dot\theta_1^2 \end{bmatrix}, \f]
/// the gravity forces \f$G = \partial V/\partial q = [0,\ -K_1 s_1 - K_2
/// s_{12},\ -K_2 s_{12}]^T\f$, and the damping matrix D of FrictionModel.
/// The total energy E = T + V obeys \f$\dot E = F\dot x - \dot q^T D \dot q\f$.

#include <array>
#include <cmath>
#include <string_view>

#include "cpdip/core/types.hpp"
#include "cpdip/model/rig.hpp"
#include "cpdip/numerics/sincos.hpp"

namespace cpdip {

/// The four equilibria of the unforced CPDIP (qd = 0, x arbitrary, taken 0).
/// Each link either points up or hangs down, in absolute terms.
enum class Equilibrium {
  kUpright,          ///< th1 = 0, th2 = 0: both links up (the controlled one)
  kDown,             ///< th1 = pi, th2 = 0: both links hanging (stable)
  kBottomUpTopDown,  ///< th1 = 0, th2 = pi: link 1 up, link 2 hanging
  kBottomDownTopUp,  ///< th1 = pi, th2 = pi: link 1 hanging, link 2 up (th1 + th2 = 2 pi)
};

/// All four, in the order above.
inline constexpr std::array<Equilibrium, 4> kAllEquilibria = {
    Equilibrium::kUpright, Equilibrium::kDown, Equilibrium::kBottomUpTopDown,
    Equilibrium::kBottomDownTopUp};

/// The command-line name: "upright", "down", "up-down", "down-up".
std::string_view ToString(Equilibrium eq);
/// Parses a name of ToString() (also "up-up" and "down-down"); throws
/// InputError naming the accepted values otherwise.
Equilibrium ParseEquilibrium(std::string_view name);

/// The state of an equilibrium: [0, th1, th2, 0, 0, 0].
State EquilibriumState(Equilibrium eq);

/// A linear model dx/dt = A dx + B dF about an equilibrium, in the state order
/// above (dx = x - x_eq).
struct Linearization {
  Equilibrium equilibrium = Equilibrium::kUpright;
  State x_eq = State::Zero();
  Matrix6 A = Matrix6::Zero();
  Vector6 B = Vector6::Zero();
};

/// The Euler-Lagrange model of one rig. Immutable once built: it keeps the rig
/// and the constant coefficients a, b, c, K1, K2, J12, J2 and D derived from it;
/// every method is const and allocation-free.
class EulerLagrangeModel {
 public:
  /// Validates `rig` (throws InputError naming the bad keys).
  explicit EulerLagrangeModel(const Rig& rig);

  const Rig& rig() const { return rig_; }

  /// M(q), symmetric positive definite. Depends on th1, th2 only.
  Matrix3 MassMatrix(const Vector3& q) const;
  /// \f$\partial M/\partial q_k\f$ for k = 0, 1, 2 (k = 0, the cart, is zero).
  std::array<Matrix3, 3> MassMatrixDerivatives(const Vector3& q) const;
  /// The Coriolis and centrifugal forces \f$C(q,\dot q)\dot q\f$.
  Vector3 BiasForces(const Vector3& q, const Vector3& qd) const;
  /// The Coriolis matrix from the Christoffel symbols of the first kind,
  /// \f$C_{kj} = \sum_i \tfrac12(\partial_i M_{kj} + \partial_j M_{ki} -
  /// \partial_k M_{ij})\dot q_i\f$, the choice for which \f$\dot M - 2C\f$ is
  /// skew-symmetric.
  Matrix3 CoriolisMatrix(const Vector3& q, const Vector3& qd) const;
  /// \f$G(q) = \partial V/\partial q\f$.
  Vector3 GravityForces(const Vector3& q) const;
  /// \f$\partial G/\partial q\f$, the gravity stiffness (symmetric).
  Matrix3 GravityStiffness(const Vector3& q) const;
  /// D of the rig's FrictionModel: generalised friction forces are -D qd.
  const Matrix3& DampingMatrix() const { return damping_; }

  /// f(x, F) = [qd, qdd]: the state derivative under cart force F (N).
  /// The hot path: sin and cos of both angles in one SIMD call (SLEEF, within
  /// 1 ULP), the angle-sum identities for th1+th2, and a closed-form
  /// symmetric 3x3 solve.
  State Derivative(const State& x, double force_n) const;

  /// sin and cos of th1 and th2 of a state.
  struct Trig {
    double s1, c1, s2, c2;
  };
  /// Derivative with the angles' sin and cos given.
  State Derivative(const State& x, double force_n, const Trig& trig) const;

  /// One classical RK4 step of length h under a constant force: the
  /// expressions of Rk4Step (numerics/rk4.hpp) over Derivative, except that
  /// the stages' sin and cos come from the step start's by the angle-sum
  /// identity, sin(th + d) = sin th cos d + cos th sin d, with cos d and sin d
  /// by their Taylor polynomials to d^6 and d^7, while each stage's increment
  /// d = (h/2) k[1..2] (or h k) is at most kTrigShiftLimit (the truncation
  /// is then below 1e-18, under an ULP); past it, SLEEF directly.
  ///
  /// `trig` carries sin and cos from step to step: on entry those of x's
  /// angles, on return those of the returned state's, shifted by the step's
  /// increment of each angle (SLEEF directly past kTrigShiftLimit) from a
  /// base: with `anchor`, SLEEF's sin/cos of x itself, computed while the
  /// stages run (no sin/cos on the single loop's critical path); without,
  /// `trig` as given. A loop anchors the first step of every period
  /// (SimulatedPlant, the lanes): the error then stays within a few ULP,
  /// since the shifts from one exact value to the next are at most the
  /// period's sub-steps, and a batch makes one SLEEF call a period instead
  /// of one a step.
  State Rk4StepConstantForce(const State& x, double force_n, double h, Trig& trig,
                             bool anchor) const;
  /// The same step with the sin and cos of x computed first.
  State Rk4StepConstantForce(const State& x, double force_n, double h) const;

  /// The constants Derivative uses, for kernels that evaluate it for many
  /// models at once (plant/lanes.hpp): M's m00 = m0 + m1 + m2, a, b, c, 2 c,
  /// J12, J2, m00 J2, the gravity terms K1 = g a, K2 = g b, and D's d00, d11,
  /// d12, d22.
  std::array<double, 14> Coefficients() const {
    return {m_total_, a_, b_, c_, two_c_, j12_, j2_, m_total_j2_, k1_, k2_, d00_, d11_, d12_, d22_};
  }

  double KineticEnergy(const State& x) const;      ///< T, J
  double PotentialEnergy(const Vector3& q) const;  ///< V, J (zero with both links horizontal)
  double TotalEnergy(const State& x) const;        ///< T + V, J
  /// \f$\dot q^T D \dot q\f$, the power the dampers take out, W.
  double DissipatedPower(const State& x) const;

  /// The analytic linearisation about `eq`:
  /// \f[ A = \begin{bmatrix} 0 & I \\ -M^{-1}\,\partial G/\partial q & -M^{-1} D
  ///     \end{bmatrix}, \quad B = \begin{bmatrix} 0 \\ M^{-1} e_1 \end{bmatrix}, \f]
  /// with M and \f$\partial G/\partial q\f$ at the equilibrium (the velocity
  /// terms are quadratic in qd and drop out).
  Linearization Linearize(Equilibrium eq) const;

 private:
  // a stage's k of Rk4StepConstantForce: its velocities and accelerations
  struct Rate {
    double v0, v1, v2, a0, a1, a2;
  };
  // Derivative's accelerations at velocities r.v0..2 and trig t, into r.a0..2
  [[gnu::always_inline]] void Accelerations(double force_n, const Trig& t, Rate& r) const;
  // Rk4StepConstantForce's stage y = x + a k, forced inline, in scalars
  // rather than Eigen vectors: the step's four stages fuse into one stretch
  // of code that the CPU overlaps, without packing and unpacking the halves
  // of a State
  [[gnu::always_inline]] Rate ShiftedStage(const State& x, double force_n, const Trig& t0,
                                           const Rate& k, double a) const;

  Rig rig_;
  double m_total_;     // m0 + m1 + m2
  double a_;           // m1 l1 + m2 Lp1
  double b_;           // m2 l2
  double c_;           // m2 Lp1 l2
  double two_c_;       // 2 c
  double j12_;         // m1 l1^2 + I1 + m2 (Lp1^2 + l2^2) + I2
  double j2_;          // m2 l2^2 + I2
  double m_total_j2_;  // m_total_ j2_
  double k1_;          // g a
  double k2_;          // g b
  Matrix3 damping_;
  double d00_, d11_, d12_, d22_;  // the entries of damping_ that can be non-zero
};

/// The largest increment of an angle (rad) for which Rk4StepConstantForce
/// shifts sin and cos instead of computing them: 0.02 rad is 160 rad/s over
/// half of a 0.25 ms step (the stages), 80 rad/s over the whole step (the
/// sin and cos carried to the next step).
inline constexpr double kTrigShiftLimit = 0.02;
/// The Taylor coefficients of sin d / d - 1 and cos d - 1 in d^2.
inline constexpr double kSin3 = -1.0 / 6.0, kSin5 = 1.0 / 120.0, kSin7 = -1.0 / 5040.0;
inline constexpr double kCos2 = -0.5, kCos4 = 1.0 / 24.0, kCos6 = -1.0 / 720.0;

// the hot path, inline so that integrators can fuse it into their steps
inline State EulerLagrangeModel::Derivative(const State& x, double force_n) const {
  // sin and cos of both angles in one SIMD call (SLEEF, numerics/sincos.hpp)
  Trig t;
  SinCos2(x[1], x[2], t.s1, t.c1, t.s2, t.c2);
  return Derivative(x, force_n, t);
}

[[gnu::always_inline]] inline void EulerLagrangeModel::Accelerations(double force_n, const Trig& t,
                                                                     Rate& r) const {
  // th1 + th2 by the angle-sum identities
  const double s1 = t.s1, c1 = t.c1, s2 = t.s2, c2 = t.c2;
  const double s12 = s1 * c2 + c1 * s2, c12 = c1 * c2 - s1 * s2;
  const double w0 = r.v0, w1 = r.v1, w2 = r.v2, w12 = w1 + w2;

  // mass matrix, upper triangle; m00 = m0 + m1 + m2 and m22 = J2 are constant
  const double m02 = -(b_ * c12);
  const double m01 = m02 - a_ * c1;
  const double m11 = j12_ + two_c_ * c2;
  const double m12 = j2_ + c_ * c2;

  // right-hand side: e1 F - D qd - C(q, qd) qd - G(q); D is diagonal but for
  // the elbow coupling of the paper's friction model, d12 = d21. Products
  // that two rows share are formed once.
  const double w1w1 = w1 * w1, cs2 = c_ * s2, gs12 = k2_ * s12;
  const double r0 = force_n - d00_ * w0 - (a_ * s1 * w1w1 + b_ * s12 * (w12 * w12));
  const double r1 = -(d11_ * w1 + d12_ * w2) + cs2 * (w2 * (w1 + w1 + w2)) + k1_ * s1 + gs12;
  const double r2 = -(d12_ * w1 + d22_ * w2) - cs2 * w1w1 + gs12;

  // symmetric 3x3 solve by the adjugate: qdd = adj(M) r / det(M). It is
  // also the shortest chain from the angles to qdd, the single loop's
  // critical path (M^-1 by the Schur complement of m00 takes two fewer
  // multiplications, and measured 8% slower alone)
  const double a00 = m11 * j2_ - m12 * m12;
  const double a01 = m02 * m12 - m01 * j2_;
  const double a02 = m01 * m12 - m02 * m11;
  const double a11 = m_total_j2_ - m02 * m02;
  const double a12 = m01 * m02 - m_total_ * m12;
  const double a22 = m_total_ * m11 - m01 * m01;
  const double inv_det = 1.0 / (m_total_ * a00 + m01 * a01 + m02 * a02);

  r.a0 = (a00 * r0 + a01 * r1 + a02 * r2) * inv_det;
  r.a1 = (a01 * r0 + a11 * r1 + a12 * r2) * inv_det;
  r.a2 = (a02 * r0 + a12 * r1 + a22 * r2) * inv_det;
}

inline State EulerLagrangeModel::Derivative(const State& x, double force_n, const Trig& t) const {
  Rate r{x[3], x[4], x[5], 0.0, 0.0, 0.0};
  Accelerations(force_n, t, r);
  State xd;
  xd << r.v0, r.v1, r.v2, r.a0, r.a1, r.a2;
  return xd;
}

namespace detail {
// sin and cos of th + d from those of th, for a small d (kTrigShiftLimit)
inline void ShiftTrig(double s, double c, double d, double& s_out, double& c_out) {
  const double d2 = d * d;
  // Estrin's scheme, not Horner's: the next stage's sin/cos wait on this,
  // and the pairs in parentheses are independent
  const double d4 = d2 * d2;
  const double sd = d + (d * d2) * ((kSin3 + d2 * kSin5) + d4 * kSin7);
  const double cd = (1.0 + d2 * kCos2) + d4 * (kCos4 + d2 * kCos6);
  s_out = s * cd + c * sd;
  c_out = c * cd - s * sd;
}

// sin and cos of the angles of x + d from those of x, shifted where both
// increments are within kTrigShiftLimit, else SLEEF's of x + d itself
inline void ShiftOrCompute(const EulerLagrangeModel::Trig& t, double d1, double d2, double th1,
                           double th2, EulerLagrangeModel::Trig& out) {
  if (std::abs(d1) <= kTrigShiftLimit && std::abs(d2) <= kTrigShiftLimit) {
    ShiftTrig(t.s1, t.c1, d1, out.s1, out.c1);
    ShiftTrig(t.s2, t.c2, d2, out.s2, out.c2);
  } else {
    SinCos2(th1, th2, out.s1, out.c1, out.s2, out.c2);
  }
}
}  // namespace detail

[[gnu::always_inline]] inline EulerLagrangeModel::Rate EulerLagrangeModel::ShiftedStage(
    const State& x, double force_n, const Trig& t0, const Rate& k, double a) const {
  // y = x + a k: its angles give the trig, its velocities are the stage's
  Rate r{x[3] + a * k.a0, x[4] + a * k.a1, x[5] + a * k.a2, 0.0, 0.0, 0.0};
  Trig t;
  detail::ShiftOrCompute(t0, a * k.v1, a * k.v2, x[1] + a * k.v1, x[2] + a * k.v2, t);
  Accelerations(force_n, t, r);
  return r;
}

[[gnu::always_inline]] inline State EulerLagrangeModel::Rk4StepConstantForce(const State& x,
                                                                             double force_n,
                                                                             double h, Trig& trig,
                                                                             bool anchor) const {
  const Trig t0 = trig;
  // the base of the next step's sin/cos: the exact one of this step's start
  // (computed alongside the stages), or the carried one
  Trig base = t0;
  if (anchor) SinCos2(x[1], x[2], base.s1, base.c1, base.s2, base.c2);
  Rate k1{x[3], x[4], x[5], 0.0, 0.0, 0.0};
  Accelerations(force_n, t0, k1);
  const Rate k2 = ShiftedStage(x, force_n, t0, k1, 0.5 * h);
  const Rate k3 = ShiftedStage(x, force_n, t0, k2, 0.5 * h);
  const Rate k4 = ShiftedStage(x, force_n, t0, k3, h);
  // x + (h/6) (k1 + 2 k2 + 2 k3 + k4), element by element as Rk4Step has it
  const double sixth_h = h / 6.0;
  const auto sum = [sixth_h](double xi, double q1, double q2, double q3, double q4) {
    return xi + sixth_h * (q1 + 2.0 * q2 + 2.0 * q3 + q4);
  };
  State next;
  next << sum(x[0], k1.v0, k2.v0, k3.v0, k4.v0), sum(x[1], k1.v1, k2.v1, k3.v1, k4.v1),
      sum(x[2], k1.v2, k2.v2, k3.v2, k4.v2), sum(x[3], k1.a0, k2.a0, k3.a0, k4.a0),
      sum(x[4], k1.a1, k2.a1, k3.a1, k4.a1), sum(x[5], k1.a2, k2.a2, k3.a2, k4.a2);
  detail::ShiftOrCompute(base, next[1] - x[1], next[2] - x[2], next[1], next[2], trig);
  return next;
}

inline State EulerLagrangeModel::Rk4StepConstantForce(const State& x, double force_n,
                                                      double h) const {
  Trig t;
  SinCos2(x[1], x[2], t.s1, t.c1, t.s2, t.c2);
  return Rk4StepConstantForce(x, force_n, h, t, false);
}

}  // namespace cpdip
