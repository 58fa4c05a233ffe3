#pragma once
/// @file
/// Fixed-size vector and matrix types used across cpdip (Eigen 3).
///
/// State order everywhere: x = [x, th1, th2, xd, th1d, th2d] (m, rad, rad,
/// m/s, rad/s, rad/s); generalised coordinates q = [x, th1, th2].

#include <Eigen/Core>

namespace cpdip {

using Vector3 = Eigen::Vector3d;              ///< q, qd, qdd or a generalised force
using Matrix3 = Eigen::Matrix3d;              ///< M(q), C(q, qd), D
using Vector6 = Eigen::Matrix<double, 6, 1>;  ///< a state or a 6-vector
using Matrix6 = Eigen::Matrix<double, 6, 6>;  ///< a state matrix A
using State = Vector6;                        ///< [x, th1, th2, xd, th1d, th2d]
/// The gain of u = -K (x - x_ref) on [x, th1, th2, xd, th1d, th2d].
using Gain = Eigen::Matrix<double, 1, 6>;

/// Whether every entry is finite, without a branch per entry (Eigen's
/// allFinite tests them one by one; a loop asks this of its state every
/// period): x - x is +0 for a finite x and NaN for an infinite or NaN one,
/// and a sum of them is 0 only if all are finite.
template <class Derived>
bool AllFinite(const Eigen::MatrixBase<Derived>& v) {
  return (v.array() - v.array()).sum() == 0.0;
}

}  // namespace cpdip
