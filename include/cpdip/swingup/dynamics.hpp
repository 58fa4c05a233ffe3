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
  /// written with std::sin and std::cos and an adjugate solve over any
  /// scalar type.
  template <class T>
  Eigen::Matrix<T, 6, 1> Derivative(const Eigen::Matrix<T, 6, 1>& x, const T& u) const {
    using std::cos;
    using std::sin;
    const auto& k = coefficients;
    const double m_total = k[0], a = k[1], b = k[2], c = k[3], j12 = k[5], j2 = k[6];
    const double k1 = k[8], k2 = k[9], d00 = k[10], d11 = k[11], d12 = k[12], d22 = k[13];
    const T s1 = sin(x[1]), c1 = cos(x[1]), s2 = sin(x[2]), c2 = cos(x[2]);
    const T s12 = s1 * c2 + c1 * s2, c12 = c1 * c2 - s1 * s2;
    const T w0 = x[3], w1 = x[4], w2 = x[5], w12 = w1 + w2;

    const T m02 = -(b * c12);
    const T m01 = m02 - a * c1;
    const T m11 = j12 + 2.0 * c * c2;
    const T m12 = j2 + c * c2;

    const T force = Force(u, w0);
    const T r0 = force - d00 * w0 - (a * s1 * w1 * w1 + b * s12 * w12 * w12);
    const T r1 = -(d11 * w1 + d12 * w2) + c * s2 * w2 * (2.0 * w1 + w2) + k1 * s1 + k2 * s12;
    const T r2 = -(d12 * w1 + d22 * w2) - c * s2 * w1 * w1 + k2 * s12;

    const T a00 = m11 * j2 - m12 * m12;
    const T a01 = m02 * m12 - m01 * j2;
    const T a02 = m01 * m12 - m02 * m11;
    const T a11 = m_total * j2 - m02 * m02;
    const T a12 = m01 * m02 - m_total * m12;
    const T a22 = m_total * m11 - m01 * m01;
    const T det = m_total * a00 + m01 * a01 + m02 * a02;

    Eigen::Matrix<T, 6, 1> xdot;
    xdot << w0, w1, w2, (a00 * r0 + a01 * r1 + a02 * r2) / det,
        (a01 * r0 + a11 * r1 + a12 * r2) / det, (a02 * r0 + a12 * r1 + a22 * r2) / det;
    return xdot;
  }
};

}  // namespace cpdip::swingup
