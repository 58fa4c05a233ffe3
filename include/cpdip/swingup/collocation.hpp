#pragma once
/// @file
/// Hermite-Simpson collocation (separated form) of the planner's model: the
/// layout of the decision variables, the defects and their exact sparse
/// Jacobian. No solver in it: swingup/plan.hpp hands it to IPOPT, and a test
/// can check its Jacobian against central differences of its defects.
///
/// Variables, for N intervals: for k = 0 .. N-1 the block [x_k, u_k, x_c,
/// u_c] (the knot and the interval's midpoint, 7 each), then [x_N, u_N],
/// then T (14 N + 8): a fixed duration is T's equal bounds
/// (swingup/problem.hpp), never another layout. Defects: per
/// interval six Hermite rows then six Simpson rows (12 N),
/// \f[ x_c - \tfrac12(x_k + x_{k+1}) - \tfrac h8 (f_k - f_{k+1}), \qquad
///     x_{k+1} - x_k - \tfrac h6 (f_k + 4 f_c + f_{k+1}), \f]
/// h = T / N, f = f(x, u) of swingup/dynamics.hpp. The command's energy
/// \f$E = \int u^2 dt\f$ is Simpson's rule on each interval, \f$\tfrac h6
/// \sum_k (u_k^2 + 4 u_c^2 + u_{k+1}^2)\f$. The Hessian of the Lagrangian
/// \f$\sigma E + \lambda^T g\f$ is exact too (forward-over-forward
/// AutoDiff): a 7 x 7 block per point, then T's row.

#include "cpdip/core/types.hpp"
#include "cpdip/swingup/dynamics.hpp"

namespace cpdip::swingup {

inline constexpr int kStates = 6;                     ///< x, th1, th2, xd, th1d, th2d
inline constexpr int kControl = kStates;              ///< the command's offset in a point
inline constexpr int kPointVars = kStates + 1;        ///< a point's variables: the states, u
inline constexpr int kIntervalVars = 2 * kPointVars;  ///< a knot and a midpoint
inline constexpr int kIntervalDefects = 2 * kStates;  ///< six Hermite rows, six Simpson rows

class HermiteSimpson {
 public:
  HermiteSimpson(const DriveModel& drive, int intervals) : drive_(drive), n_(intervals) {}

  int intervals() const { return n_; }
  int NumVars() const { return kIntervalVars * n_ + kPointVars + 1; }
  int NumDefects() const { return kIntervalDefects * n_; }
  /// the offset of knot k (0 .. N) and of midpoint k (0 .. N-1)
  static int Knot(int k) { return kIntervalVars * k; }
  static int Mid(int k) { return kIntervalVars * k + kPointVars; }
  int TimeIndex() const { return kIntervalVars * n_ + kPointVars; }  ///< T, the last variable
  double Duration(const double* z) const { return z[TimeIndex()]; }

  /// the 12 N defects at z (NumVars() values)
  void Defects(const double* z, double* g) const;
  /// each defect row depends on three points (7 each) and on T
  int JacobianNonZeros() const { return NumDefects() * (3 * kPointVars + 1); }
  /// the row and column of every non-zero, in the order JacobianValues fills
  void JacobianPattern(int* rows, int* cols) const;
  /// d defects / d z at z (forward-mode AutoDiff through f)
  void JacobianValues(const double* z, double* values) const;

  /// E at z, V^2 s, and its gradient (NumVars() values, overwritten)
  double Energy(const double* z) const;
  void EnergyGradient(const double* z, double* grad) const;

  /// the Hessian of sigma E + lambda^T g, its lower triangle: per point the
  /// 28 entries of its block (rows >= columns), then per point its 7
  /// entries in T's row, and T's own
  int HessianNonZeros() const { return (2 * n_ + 1) * (28 + kPointVars) + 1; }
  void HessianPattern(int* rows, int* cols) const;
  void HessianValues(const double* z, double sigma, const double* lambda, double* values) const;

 private:
  DriveModel drive_;
  int n_;
};

}  // namespace cpdip::swingup
