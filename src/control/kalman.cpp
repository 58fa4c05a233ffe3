#include "cpdip/control/kalman.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>
#include <cmath>

#include "cpdip/control/design.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/numerics/linear_response.hpp"
#include "cpdip/numerics/riccati.hpp"

namespace cpdip {

namespace {

void CheckMatrix(const Eigen::MatrixXd& m, Eigen::Index rows, Eigen::Index cols, const char* name) {
  if (m.rows() != rows || m.cols() != cols) {
    throw InputError(
        fmt::format("kalman: {} is {}x{}: expected {}x{}", name, m.rows(), m.cols(), rows, cols));
  }
  if (!m.allFinite()) throw InputError(fmt::format("kalman: {} has a non-finite entry", name));
}

void CheckCovariance(const Eigen::MatrixXd& m, const char* name, bool definite) {
  if ((m - m.transpose()).cwiseAbs().maxCoeff() > 1e-12 * (1.0 + m.cwiseAbs().maxCoeff())) {
    throw InputError(fmt::format("kalman: {} is not symmetric: expected a covariance", name));
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(m);
  const double smallest = eig.eigenvalues().minCoeff();
  const double scale = std::max(1e-300, eig.eigenvalues().cwiseAbs().maxCoeff());
  if (definite ? !(smallest > 0.0) : smallest < -1e-12 * scale) {
    throw InputError(
        fmt::format("kalman: {} has the eigenvalue {:.3g}: expected a positive {} covariance", name,
                    smallest, definite ? "definite (every measurement noisy)" : "semi-definite"));
  }
}

}  // namespace

KalmanDesign DiscreteKalman(const Eigen::MatrixXd& Ad, const Eigen::MatrixXd& Bd,
                            const Eigen::MatrixXd& C, const Eigen::MatrixXd& W,
                            const Eigen::MatrixXd& V, double period_s) {
  const Eigen::Index n = Ad.rows(), p = C.rows();
  CheckMatrix(Ad, n, n, "Ad");
  CheckMatrix(Bd, n, Bd.cols(), "Bd");
  CheckMatrix(C, p, n, "C");
  CheckMatrix(W, n, n, "W");
  CheckMatrix(V, p, p, "V");
  CheckCovariance(W, "W (the process noise)", false);
  CheckCovariance(V, "V (the measurement noise)", true);
  if (!(period_s > 0.0) || !std::isfinite(period_s)) {
    throw InputError(fmt::format("kalman: period {} s: expected a finite period > 0", period_s));
  }
  KalmanDesign k;
  k.Ad = Ad;
  k.Bd = Bd;
  k.C = C;
  k.W = W;
  k.V = V;
  k.period_s = period_s;
  // the filter's DARE is the control DARE of the dual system
  const RiccatiSolution s = SolveDare(Ad.transpose(), C.transpose(), W, V);
  k.P = 0.5 * (s.P + s.P.transpose());
  k.relative_residual = s.relative_residual;
  const Eigen::MatrixXd S = C * k.P * C.transpose() + V;  // the innovation's covariance
  k.L = S.llt().solve(C * k.P).transpose();               // P C^T S^-1 (S, P symmetric)
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
  k.P_posterior = (I - k.L * C) * k.P;
  // eig((I - L C) Ad) = eig(Ad^T (I - L C)^T) = eig(Ad^T - (Ad^T C^T) L^T)
  k.estimator_poles =
      ClosedLoopPoles(Ad.transpose(), Ad.transpose() * C.transpose(), k.L.transpose(), period_s);
  return k;
}

SampledModel SampledUprightModel(const Rig& rig, double period_s) {
  // the input in volts: the rig's drive folded into the linearisation
  const DesignModel m = WithDrive(MakeDesignModel(rig, "el"), rig.actuator, rig.actuator.model);
  const ZeroOrderHold zoh = DiscretizeZoh(m.A, m.B, period_s);
  SampledModel s;
  s.Ad = zoh.Phi;
  s.Bd = zoh.Gamma;
  s.C = Eigen::MatrixXd::Zero(3, 6);
  s.C.leftCols(3).setIdentity();
  return s;
}

Eigen::Matrix<double, 6, 1> DefaultProcessNoise(double period_s) {
  const double h = period_s, pos = 0.25 * h * h * h * h, rate = h * h;
  const double cart = 1.0, link = 100.0;  // (1 m/s^2)^2, (10 rad/s^2)^2
  Eigen::Matrix<double, 6, 1> w;
  w << pos * cart, pos * link, pos * link, rate * cart, rate * link, rate * link;
  return w;
}

Eigen::Vector3d DefaultMeasurementNoise(const Rig& rig, const Eigen::Vector3d& noise_variance) {
  const Eigen::Vector3d res = ControllerParams::FromRig(rig).resolution;
  return noise_variance + res.cwiseProduct(res) / 12.0;
}

EstimatorModel DesignEstimatorModel(const Rig& rig, double period_s, EstimatorKind kind,
                                    const std::optional<Eigen::Matrix<double, 6, 1>>& process_noise,
                                    const Eigen::Vector3d& measurement_noise) {
  const Eigen::Matrix<double, 6, 1> w = process_noise.value_or(DefaultProcessNoise(period_s));
  if (!(w.array() >= 0.0).all() || !w.allFinite() || !(measurement_noise.array() > 0.0).all() ||
      !measurement_noise.allFinite()) {
    throw InputError(fmt::format(
        "estimator: process noise [{}] and measurement noise [{}]: expected finite variances, "
        "W >= 0 and V > 0",
        fmt::join(w, ", "), fmt::join(measurement_noise, ", ")));
  }
  const SampledModel m = SampledUprightModel(rig, period_s);
  KalmanDesign d;
  try {
    d = DiscreteKalman(m.Ad, m.Bd, m.C, w.asDiagonal().toDenseMatrix(),
                       measurement_noise.asDiagonal().toDenseMatrix(), period_s);
  } catch (const InputError& e) {
    throw InputError(fmt::format("estimator: the {} estimator of rig '{}' at {} s: {}",
                                 ToString(kind), rig.name, period_s, e.what()));
  }
  EstimatorModel e;
  e.Ad = d.Ad;
  e.Bd = d.Bd;
  e.L = d.L;
  e.W = d.W;  // (what a running loop's tuning reads the noise back from)
  e.V = d.V;
  if (kind == EstimatorKind::kExtendedKalman || kind == EstimatorKind::kPlanKalman) {
    if (kind == EstimatorKind::kExtendedKalman) {
      e.model = std::make_shared<const EulerLagrangeModel>(rig);
      e.actuator = rig.actuator;
    }
    e.P0 = d.P_posterior;
  }
  return e;
}

LqgAnalysis AnalyseLqg(const KalmanDesign& f, const Gain& K) {
  const Eigen::Index n = f.Ad.rows();
  if (n != 6 || f.Bd.cols() != 1) {
    throw InputError("kalman: the LQG analysis needs the rig's 6-state, 1-input model");
  }
  if (!K.allFinite()) throw InputError("kalman: the gain K must be finite");
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
  const Eigen::MatrixXd LC = f.L * f.C, ABK = f.Ad - f.Bd * K;
  // z = [x; xp], xp = x_k|k-1; x_k|k = (I - L C) xp + L C x; u = -K x_k|k.
  // Broken at the plant input: the plant takes u_in, the estimator predicts
  // with the command it computed, u_out = -K_loop z.
  LqgAnalysis a;
  a.A = Eigen::MatrixXd::Zero(2 * n, 2 * n);
  a.A.topLeftCorner(n, n) = f.Ad;
  a.A.bottomLeftCorner(n, n) = ABK * LC;
  a.A.bottomRightCorner(n, n) = ABK * (I - LC);
  a.B = Eigen::MatrixXd::Zero(2 * n, 1);
  a.B.topRows(n) = f.Bd;
  a.K_loop = Eigen::MatrixXd::Zero(1, 2 * n);
  a.K_loop.leftCols(n) = K * LC;
  a.K_loop.rightCols(n) = K * (I - LC);
  a.closed_loop_poles = ClosedLoopPoles(a.A, a.B, a.K_loop, f.period_s);
  a.margins = LoopMargins(a.A, a.B, a.K_loop, f.period_s);
  a.state_feedback_margins = LoopMargins(f.Ad, f.Bd, K, f.period_s);
  return a;
}

}  // namespace cpdip
