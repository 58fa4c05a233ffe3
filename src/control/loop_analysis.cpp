#include "cpdip/control/loop_analysis.hpp"

#include <fmt/format.h>

#include <cmath>
#include <optional>

#include "cpdip/control/derivative_filter.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/numerics/linear_response.hpp"
#include "cpdip/numerics/spectral.hpp"

namespace cpdip {

SampledDrivePlant SampledPlantWithDrive(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                        double lag_s, int delay_periods, double period_s) {
  if (!(lag_s >= 0.0) || !std::isfinite(lag_s)) {
    throw InputError(fmt::format("the drive's lag {} s: expected a finite lag >= 0", lag_s));
  }
  if (delay_periods < 0) {
    throw InputError(
        fmt::format("the drive's dead time {} periods: expected 0 or more", delay_periods));
  }
  const Eigen::Index n = A.rows();
  if (A.cols() != n || B.rows() != n || B.cols() != 1) {
    throw InputError(fmt::format("the plant with the drive: A {}x{}, B {}x{} do not match",
                                 A.rows(), A.cols(), B.rows(), B.cols()));
  }
  // the plant and the lag, continuous, then sampled: [x; v], input w
  const bool lagged = lag_s > 0.0;
  const Eigen::Index m = n + (lagged ? 1 : 0);
  Eigen::MatrixXd Ac = Eigen::MatrixXd::Zero(m, m), Bc = Eigen::MatrixXd::Zero(m, 1);
  Ac.topLeftCorner(n, n) = A;
  if (lagged) {
    Ac.block(0, n, n, 1) = B;
    Ac(n, n) = -1.0 / lag_s;
    Bc(n, 0) = 1.0 / lag_s;
  } else {
    Bc.topRows(n) = B;
  }
  const ZeroOrderHold z = DiscretizeZoh(Ac, Bc, period_s);
  // the dead time's shift states [w1 .. wd]: w1 <- u, wj <- w(j-1); the plant's input is wd
  const Eigen::Index d = delay_periods, N = m + d;
  SampledDrivePlant out;
  out.plant_states = n;
  out.A = Eigen::MatrixXd::Zero(N, N);
  out.B = Eigen::MatrixXd::Zero(N, 1);
  out.A.topLeftCorner(m, m) = z.Phi;
  if (d == 0) {
    out.B.topRows(m) = z.Gamma;
  } else {
    out.A.block(0, m + d - 1, m, 1) = z.Gamma;
    out.B(m, 0) = 1.0;
    for (Eigen::Index j = 1; j < d; ++j) out.A(m + j, m + j - 1) = 1.0;
  }
  return out;
}

LinearEstimator FiltersAsLinear(const FilterParams& f, double period_s) {
  LinearEstimator e;
  e.Ae = Eigen::MatrixXd::Zero(6, 6);
  e.Be = Eigen::MatrixXd::Zero(6, 3);
  e.Ee = Eigen::MatrixXd::Zero(6, 1);
  e.Ce = Eigen::MatrixXd::Zero(6, 6);
  e.De = Eigen::MatrixXd::Zero(6, 3);
  const double cutoff[3] = {f.cart_cutoff_hz, f.link_cutoff_hz, f.link_cutoff_hz};
  for (int i = 0; i < 3; ++i) {
    const DerivativeFilter h(cutoff[i], f.damping, period_s);
    // rate = b0 y + s1; s1' = -a1 rate + s2; s2' = b2 y - a2 rate
    const int s1 = 2 * i, s2 = 2 * i + 1;
    e.De(i, i) = 1.0;
    e.De(3 + i, i) = h.b0();
    e.Ce(3 + i, s1) = 1.0;
    e.Ae(s1, s1) = -h.a1();
    e.Ae(s1, s2) = 1.0;
    e.Be(s1, i) = -h.a1() * h.b0();
    e.Ae(s2, s1) = -h.a2();
    e.Be(s2, i) = h.b2() - h.a2() * h.b0();
  }
  return e;
}

LinearEstimator KalmanAsLinear(const EstimatorModel& k) {
  Eigen::Matrix<double, 6, 6> ILC = Eigen::Matrix<double, 6, 6>::Identity();
  ILC.leftCols<3>() -= k.L;
  const Eigen::Matrix<double, 6, 6> M = ILC * k.Ad;
  const Eigen::Matrix<double, 6, 1> N = ILC * k.Bd;
  LinearEstimator e;
  // z = [xh_{k-1}; u_{k-1}]
  e.Ce = Eigen::MatrixXd::Zero(6, 7);
  e.Ce.leftCols(6) = M;
  e.Ce.col(6) = N;
  e.De = k.L;
  e.Ae = Eigen::MatrixXd::Zero(7, 7);
  e.Ae.topRows(6) = e.Ce;
  e.Be = Eigen::MatrixXd::Zero(7, 3);
  e.Be.topRows(6) = k.L;
  e.Ee = Eigen::MatrixXd::Zero(7, 1);
  e.Ee(6, 0) = 1.0;
  return e;
}

LinearEstimator FullStateAsLinear() {
  LinearEstimator e;
  e.Ae = Eigen::MatrixXd::Zero(0, 0);
  e.Be = Eigen::MatrixXd::Zero(0, 6);
  e.Ee = Eigen::MatrixXd::Zero(0, 1);
  e.Ce = Eigen::MatrixXd::Zero(6, 0);
  e.De = Eigen::MatrixXd::Identity(6, 6);
  return e;
}

SampledLoopAnalysis AnalyseSampledLoop(const SampledDrivePlant& plant, const LinearEstimator& est,
                                       const Gain& K, double period_s, bool full_state) {
  const Eigen::Index N = plant.A.rows(), ny = full_state ? 6 : 3, nz = est.Ae.rows();
  if (plant.plant_states != 6 || est.De.rows() != 6 || est.De.cols() != ny || est.Ce.cols() != nz ||
      est.Be.cols() != ny) {
    throw InputError("the sampled loop: the plant, the estimator and the readings do not match");
  }
  if (!K.allFinite()) throw InputError("the sampled loop: the gain K must be finite");
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(ny, N);
  C.leftCols(ny).setIdentity();
  // v = -K (Ce z + De C p); z' = Ae z + Be C p + Ee v
  const Eigen::MatrixXd KC = K * est.Ce, KD = K * est.De * C;
  SampledLoopAnalysis a;
  a.A = Eigen::MatrixXd::Zero(N + nz, N + nz);
  a.A.topLeftCorner(N, N) = plant.A;
  if (nz > 0) {
    a.A.bottomLeftCorner(nz, N) = est.Be * C - est.Ee * KD;
    a.A.bottomRightCorner(nz, nz) = est.Ae - est.Ee * KC;
  }
  a.B = Eigen::MatrixXd::Zero(N + nz, 1);
  a.B.topRows(N) = plant.B;
  a.K_loop = Eigen::MatrixXd::Zero(1, N + nz);
  a.K_loop.leftCols(N) = KD;
  if (nz > 0) a.K_loop.rightCols(nz) = KC;
  a.closed_loop_poles = ClosedLoopPoles(a.A, a.B, a.K_loop, period_s);
  for (const Pole& p : a.closed_loop_poles) {
    a.spectral_radius = std::max(a.spectral_radius, std::abs(p.value));
  }
  a.margins = LoopMargins(a.A, a.B, a.K_loop, period_s);
  // the gain margins where the loop's largest |z| reaches 1, by the
  // eigenvalues themselves (no frequency grid between the check and what
  // the loop does; LoopMargins', from the frequency response on a grid,
  // came within 1% on fig6's Kalman loop: 0.2369 against 0.2393)
  a.margins.gain_upper.reset();
  a.margins.gain_lower.reset();
  if (a.spectral_radius < 1.0) {
    const auto stable = [&](double g) {
      return Eigenvalues(a.A - g * a.B * a.K_loop).cwiseAbs().maxCoeff() < 1.0;
    };
    const auto edge = [&](double factor, double bound) -> std::optional<double> {
      double in = 1.0, out = factor;
      while (stable(out)) {
        in = out;
        out *= factor;
        if (factor > 1.0 ? out > bound : out < bound) return std::nullopt;
      }
      // bisection in the logarithm, to 1e-9 of the factor
      while (std::abs(std::log(out / in)) > 1e-9) {
        const double mid = std::sqrt(in * out);
        (stable(mid) ? in : out) = mid;
      }
      return std::sqrt(in * out);
    };
    a.margins.gain_upper = edge(1.25, 1e4);
    a.margins.gain_lower = edge(0.8, 1e-4);
  }
  return a;
}

}  // namespace cpdip
