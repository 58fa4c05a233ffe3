#pragma once
/// @file
/// Exact response of a linear time-invariant system to a constant input.
///
/// For \f$\dot x = A x + B u\f$ with u constant over a step of length h,
/// \f[ x_{k+1} = \Phi x_k + \Gamma u, \quad
///     \begin{bmatrix}\Phi & \Gamma \\ 0 & I\end{bmatrix}
///     = \exp\Big(h \begin{bmatrix} A & B \\ 0 & 0\end{bmatrix}\Big) \f]
/// (the zero-order-hold discretisation; Eigen's scaling-and-squaring Pade
/// matrix exponential).

#include <Eigen/Core>
#include <vector>

namespace cpdip {

/// Phi and Gamma of the zero-order-hold discretisation at step `h`.
struct ZeroOrderHold {
  Eigen::MatrixXd Phi;    ///< n x n
  Eigen::MatrixXd Gamma;  ///< n x m
};

/// Throws InputError on mismatched sizes or a non-finite or non-positive h.
ZeroOrderHold DiscretizeZoh(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, double h);

/// x(0), x(h), ..., x(steps h) under the constant input u.
std::vector<Eigen::VectorXd> LinearResponse(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                            const Eigen::VectorXd& x0, const Eigen::VectorXd& u,
                                            double h, int steps);

}  // namespace cpdip
