#pragma once
/// @file
/// The swing-up planner's model: the rig's Euler-Lagrange dynamics with its
/// drive folded in, as a template over the scalar type, so that the planner
/// takes exact first derivatives by Eigen's forward-mode AutoDiff.
///
/// The input is the command u (V), as the loop writes it. The drive's law
/// (plant/actuator.hpp) is linear in u and the cart speed:
/// \f$F = \alpha u + \beta \dot x\f$, with \f$\alpha = k_F, \beta = 0\f$ in
/// force mode and \f$\alpha = g_v s_v, \beta = -g_v\f$ in speed mode. Its
/// force limit is not a clamp here but a constraint of the plan (a plan
/// stays within it, so the rig's clamp never acts along it).
///
/// What the plan leaves out, and the tracking feedback answers for: the
/// cart's Coulomb friction and stiction (the simulator's stick-slip rail),
/// the sensors, the filters and the noise.

#include <array>
#include <cmath>

#include <Eigen/Core>

#include "cpdip/model/euler_lagrange.hpp"
#include "cpdip/model/euler_lagrange_terms.hpp"
#include "cpdip/model/rig.hpp"

namespace cpdip::swingup {

/// The constants of the planner's model: EulerLagrangeModel::Coefficients()
/// and the drive's alpha, beta.
struct DriveModel {
  std::array<double, 14>
      coefficients{};  ///< m00, a, b, c, 2c, J12, J2, m00 J2, K1, K2, d00, d11, d12, d22
  double alpha = 1.0;  ///< N per V
  double beta = 0.0;   ///< N s/m, on the cart speed

  /// The rig's model and its drive (`actuator.model`).
  static DriveModel Of(const EulerLagrangeModel& model) {
    DriveModel d;
    d.coefficients = model.Coefficients();
    const ActuatorParams& a = model.rig().actuator;
    if (a.model == ActuatorModel::kSpeed) {
      d.alpha = a.speed_loop_gain * a.speed_per_volt;
      d.beta = -a.speed_loop_gain;
    } else {
      d.alpha = a.newton_per_volt;
      d.beta = 0.0;
    }
    return d;
  }

  /// The drive's force, N, for command u and cart speed xd (unclamped).
  template <class T>
  T Force(const T& u, const T& xd) const {
    return alpha * u + beta * xd;
  }

  /// f(x, u): the state derivative [qd, qdd] under command u. The same
  /// equations as EulerLagrangeModel::Derivative (its header gives them),
  /// over any scalar type (model/euler_lagrange_terms.hpp: std::sin and
  /// std::cos, an adjugate solve).
  template <class T>
  Eigen::Matrix<T, 6, 1> Derivative(const Eigen::Matrix<T, 6, 1>& x, const T& u) const {
    const auto& k = coefficients;
    const ElTerms<double> terms{k[0], k[1], k[2],  k[3],  k[5],  k[6],
                                k[8], k[9], k[10], k[11], k[12], k[13]};
    return ElDerivative(terms, x, Force(u, x[3]));
  }
};

}  // namespace cpdip::swingup
