#pragma once
/// @file
/// The Euler-Lagrange model's derivative (model/euler_lagrange.hpp's
/// equations) as a template over the scalar of the state (T) and of the
/// coefficients (K: double, or T itself when the coefficients are unknowns):
/// the one transcription the swing-up planner's AutoDiff model
/// (swingup/dynamics.hpp) and the logged run's fit (ident/log_fit.cpp) share.

#include <Eigen/Core>

#include <cmath>

namespace cpdip {

/// The model's coefficients (EulerLagrangeModel::Coefficients' names).
template <class K>
struct ElTerms {
  K m_total, a, b, c, j12, j2, k1, k2, d00, d11, d12, d22;
};

/// [qd, qdd] for the state x and the total horizontal force on the cart
/// (the drive's, less the rail's friction beyond its viscous d00): the mass
/// matrix solved by its adjugate.
template <class T, class K>
Eigen::Matrix<T, 6, 1> ElDerivative(const ElTerms<K>& k, const Eigen::Matrix<T, 6, 1>& x,
                                    const T& force) {
  using std::cos;
  using std::sin;
  const T s1 = sin(x[1]), c1 = cos(x[1]), s2 = sin(x[2]), c2 = cos(x[2]);
  const T s12 = s1 * c2 + c1 * s2, c12 = c1 * c2 - s1 * s2;
  const T w0 = x[3], w1 = x[4], w2 = x[5], w12 = w1 + w2;

  const T m02 = -(k.b * c12);
  const T m01 = m02 - k.a * c1;
  const T m11 = k.j12 + 2.0 * k.c * c2;
  const T m12 = k.j2 + k.c * c2;

  const T r0 = force - k.d00 * w0 - (k.a * s1 * w1 * w1 + k.b * s12 * w12 * w12);
  const T r1 =
      -(k.d11 * w1 + k.d12 * w2) + k.c * s2 * w2 * (2.0 * w1 + w2) + k.k1 * s1 + k.k2 * s12;
  const T r2 = -(k.d12 * w1 + k.d22 * w2) - k.c * s2 * w1 * w1 + k.k2 * s12;

  const T a00 = m11 * k.j2 - m12 * m12;
  const T a01 = m02 * m12 - m01 * k.j2;
  const T a02 = m01 * m12 - m02 * m11;
  const T a11 = k.m_total * k.j2 - m02 * m02;
  const T a12 = m01 * m02 - k.m_total * m12;
  const T a22 = k.m_total * m11 - m01 * m01;
  const T det = k.m_total * a00 + m01 * a01 + m02 * a02;

  Eigen::Matrix<T, 6, 1> xdot;
  xdot << w0, w1, w2, (a00 * r0 + a01 * r1 + a02 * r2) / det,
      (a01 * r0 + a11 * r1 + a12 * r2) / det, (a02 * r0 + a12 * r1 + a22 * r2) / det;
  return xdot;
}

}  // namespace cpdip
