#pragma once
/// @file
/// Linear-quadratic regulators and Bryson's rule.
///
/// Convention (MATLAB `lqr`/`dlqr`, python-control, Drake): u = -K x.
///
/// Continuous time minimises \f$J = \int_0^\infty (x^T Q x + u^T R u)\,dt\f$
/// (the paper's eq 25 has a factor 1/2, which scales J but not K):
/// \f$K = R^{-1} B^T P\f$ with P the stabilising CARE solution, and the
/// optimal cost from x0 is \f$x_0^T P x_0\f$.
///
/// Discrete time (MATLAB `dlqr` on the plant discretised with `c2d`): the
/// plant is discretised exactly with a zero-order hold at the sample period,
/// \f$x_{k+1} = \Phi x_k + \Gamma u_k\f$, and Q, R weight each sample:
/// \f$J = \sum_k (x_k^T Q x_k + u_k^T R u_k)\f$, \f$K = (R + \Gamma^T P
/// \Gamma)^{-1}\Gamma^T P \Phi\f$ with P the stabilising DARE solution.
///
/// Bryson's rule (eqs 29-30): \f$Q = \mathrm{diag}(1/e_i^2)\f$ from the largest
/// acceptable error of each state (infinite: no weight), \f$R = 1/u_{max}^2\f$.

#include <Eigen/Core>
#include <vector>

#include "cpdip/numerics/riccati.hpp"

namespace cpdip {

struct LqrResult {
  Eigen::MatrixXd K;               ///< m x n, u = -K x
  Eigen::MatrixXd P;               ///< n x n, the Riccati solution (cost-to-go matrix)
  double relative_residual = 0.0;  ///< of the Riccati equation, see riccati.hpp
};

/// Continuous-time LQR.
LqrResult Lqr(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
              const Eigen::MatrixXd& R, const RiccatiOptions& options = {});

/// Discrete-time LQR for x_{k+1} = A x_k + B u_k (the plant already discrete).
LqrResult DiscreteLqr(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                      const Eigen::MatrixXd& R, const RiccatiOptions& options = {});

/// Discrete-time LQR of the continuous plant (A, B) sampled with a zero-order
/// hold at `period_s` (MATLAB: dlqr(c2d(ss(A,B,..), Ts).A, ..B, Q, R)).
LqrResult SampledLqr(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                     const Eigen::MatrixXd& R, double period_s, const RiccatiOptions& options = {});

/// Bryson's rule. `max_errors` may hold +inf (no weight on that state);
/// every other entry must be finite and > 0, and u_max finite and > 0.
struct BrysonWeights {
  Eigen::MatrixXd Q;
  Eigen::MatrixXd R;
};
BrysonWeights Bryson(const std::vector<double>& max_errors, double u_max);

}  // namespace cpdip
