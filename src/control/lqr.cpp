#include "cpdip/control/lqr.hpp"

#include <fmt/format.h>

#include <Eigen/Cholesky>
#include <cmath>

#include "cpdip/numerics/linear_response.hpp"

namespace cpdip {

LqrResult Lqr(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
              const Eigen::MatrixXd& R, const RiccatiOptions& options) {
  const RiccatiSolution s = SolveCare(A, B, Q, R, options);
  LqrResult out;
  out.P = s.P;
  out.K = (0.5 * (R + R.transpose())).llt().solve(B.transpose() * s.P);
  out.relative_residual = s.relative_residual;
  return out;
}

LqrResult DiscreteLqr(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                      const Eigen::MatrixXd& R, const RiccatiOptions& options) {
  const RiccatiSolution s = SolveDare(A, B, Q, R, options);
  LqrResult out;
  out.P = s.P;
  const Eigen::MatrixXd rs = 0.5 * (R + R.transpose()) + B.transpose() * s.P * B;
  out.K = rs.llt().solve(B.transpose() * s.P * A);
  out.relative_residual = s.relative_residual;
  return out;
}

LqrResult SampledLqr(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                     const Eigen::MatrixXd& R, double period_s, const RiccatiOptions& options) {
  if (!(period_s > 0.0) || !std::isfinite(period_s)) {
    throw InputError(fmt::format("sample period {} s: expected a finite period > 0", period_s));
  }
  const ZeroOrderHold d = DiscretizeZoh(A, B, period_s);
  return DiscreteLqr(d.Phi, d.Gamma, Q, R, options);
}

BrysonWeights Bryson(const std::vector<double>& max_errors, double u_max) {
  if (max_errors.empty()) throw InputError("Bryson's rule: no state errors given");
  const auto n = static_cast<Eigen::Index>(max_errors.size());
  BrysonWeights w;
  w.Q = Eigen::MatrixXd::Zero(n, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double e = max_errors[static_cast<std::size_t>(i)];
    if (std::isinf(e) && e > 0) continue;  // no weight on this state
    if (!(e > 0.0) || !std::isfinite(e)) {
      throw InputError(fmt::format(
          "Bryson's rule: largest error of state {} = {}: expected a finite number > 0, or inf "
          "for no weight",
          i + 1, e));
    }
    w.Q(i, i) = 1.0 / (e * e);
  }
  if (!(u_max > 0.0) || !std::isfinite(u_max)) {
    throw InputError(
        fmt::format("Bryson's rule: largest input {} : expected a finite number > 0", u_max));
  }
  w.R = Eigen::MatrixXd::Constant(1, 1, 1.0 / (u_max * u_max));
  return w;
}

}  // namespace cpdip
