#include "cpdip/numerics/linear_response.hpp"

#include <fmt/format.h>

#include <cmath>
#include <unsupported/Eigen/MatrixFunctions>

#include "cpdip/core/error.hpp"

namespace cpdip {

ZeroOrderHold DiscretizeZoh(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, double h) {
  const Eigen::Index n = A.rows(), m = B.cols();
  if (A.cols() != n || B.rows() != n) {
    throw InputError(
        fmt::format("zero-order hold: A is {}x{} and B is {}x{}; expected n x n and "
                    "n x m",
                    A.rows(), A.cols(), B.rows(), B.cols()));
  }
  if (!(h > 0.0) || !std::isfinite(h)) {
    throw InputError(fmt::format("zero-order hold: step {} s, expected a finite step > 0", h));
  }
  Eigen::MatrixXd aug = Eigen::MatrixXd::Zero(n + m, n + m);
  aug.topLeftCorner(n, n) = A * h;
  aug.topRightCorner(n, m) = B * h;
  const Eigen::MatrixXd e = aug.exp();
  return {e.topLeftCorner(n, n), e.topRightCorner(n, m)};
}

std::vector<Eigen::VectorXd> LinearResponse(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                            const Eigen::VectorXd& x0, const Eigen::VectorXd& u,
                                            double h, int steps) {
  const ZeroOrderHold d = DiscretizeZoh(A, B, h);
  if (x0.size() != A.rows() || u.size() != B.cols() || steps < 0) {
    throw InputError("linear response: x0 or u has the wrong size, or steps < 0");
  }
  std::vector<Eigen::VectorXd> out;
  out.reserve(static_cast<std::size_t>(steps) + 1);
  out.push_back(x0);
  const Eigen::VectorXd gu = d.Gamma * u;
  for (int k = 0; k < steps; ++k) out.push_back(d.Phi * out.back() + gu);
  return out;
}

}  // namespace cpdip
