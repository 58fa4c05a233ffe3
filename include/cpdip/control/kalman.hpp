#pragma once
/// @file
/// The steady-state Kalman filter of the sampled rig, and the LQG loop it
/// makes with a gain K (issue 29, docs/estimation.md).
///
/// The model: x_{k+1} = Ad x_k + Bd u_k + w_k, y_k = C x_k + v_k, w ~ N(0, W),
/// v ~ N(0, V). P is the steady a-priori error covariance, the stabilising
/// solution of the filter's DARE
///   P = Ad P Ad^T - Ad P C^T (C P C^T + V)^-1 C P Ad^T + W
/// (the control DARE of (Ad^T, C^T, W, V): solved by SolveDare), and L the
/// gain of the measurement update
///   x_k|k = x_k|k-1 + L (y_k - C x_k|k-1),   L = P C^T (C P C^T + V)^-1
/// (MATLAB's dlqe M, kalman's innovation gain; python-control's dlqe L is
/// Ad M). The prediction x_k+1|k = Ad x_k|k + Bd u_k. The estimator's error
/// e_k = x_k - x_k|k-1 obeys e_k+1 = Ad (I - L C) e_k: its poles are
/// eig((I - L C) Ad).

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "cpdip/control/analysis.hpp"
#include "cpdip/control/controller.hpp"
#include "cpdip/model/rig.hpp"

namespace cpdip {

struct KalmanDesign {
  Eigen::MatrixXd Ad, Bd, C, W, V;
  Eigen::MatrixXd L;                  ///< n x p, the measurement update's gain
  Eigen::MatrixXd P;                  ///< n x n, the steady a-priori error covariance
  Eigen::MatrixXd P_posterior;        ///< (I - L C) P, the a-posteriori one
  std::vector<Pole> estimator_poles;  ///< eig((I - L C) Ad), z-plane
  double period_s = 1e-3;
  double relative_residual = 0.0;  ///< of the DARE
};

/// The filter of (Ad, Bd, C, W, V) at `period_s`. InputError (naming the
/// matrix) on mismatched sizes, non-finite entries, W not symmetric positive
/// semi-definite or V not symmetric positive definite; RiccatiError when no
/// stabilising solution exists ((Ad, C) not detectable).
KalmanDesign DiscreteKalman(const Eigen::MatrixXd& Ad, const Eigen::MatrixXd& Bd,
                            const Eigen::MatrixXd& C, const Eigen::MatrixXd& W,
                            const Eigen::MatrixXd& V, double period_s);

/// The rig's upright linearisation with its drive folded in (the input in
/// volts, as the runtime's prediction), sampled with a zero-order hold at Ts;
/// C the three positions.
struct SampledModel {
  Eigen::MatrixXd Ad, Bd, C;
};
SampledModel SampledUprightModel(const Rig& rig, double period_s);

/// The default process noise, stated: unmodelled accelerations held over a
/// period, white between periods, of 1 m/s^2 on the cart and 10 rad/s^2 on
/// each joint (standard deviations): w_pos = (Ts^2 / 2)^2 q, w_rate = Ts^2 q.
Eigen::Matrix<double, 6, 1> DefaultProcessNoise(double period_s);
/// The default measurement noise: `noise_variance` (m^2, rad^2, rad^2) plus
/// each encoder's quantisation, resolution^2 / 12.
Eigen::Vector3d DefaultMeasurementNoise(const Rig& rig, const Eigen::Vector3d& noise_variance);

/// The controller's model-based estimator for `rig` at `period_s`: the
/// Kalman filter of SampledUprightModel with W = diag(process_noise, else
/// DefaultProcessNoise) and V = diag(measurement_noise) (Ad, Bd, L); for the
/// EKF also the rig's Euler-Lagrange model, its drive, W, V and, as the first
/// covariance, the steady filter's a-posteriori P. InputError when the rig's
/// filter has no stabilising solution.
EstimatorModel DesignEstimatorModel(const Rig& rig, double period_s, EstimatorKind kind,
                                    const std::optional<Eigen::Matrix<double, 6, 1>>& process_noise,
                                    const Eigen::Vector3d& measurement_noise);

/// The loop u_k = -K x_k|k with the filter: its poles (z-plane) and its
/// margins at the plant input, beside the state-feedback loop's (the LQR's,
/// u_k = -K x_k on the same sampled plant).
struct LqgAnalysis {
  std::vector<Pole> closed_loop_poles;  ///< of the plant and the estimator together
  Margins margins;                      ///< the LQG loop broken at the plant input
  Margins state_feedback_margins;       ///< u = -K x, the same plant
  /// the augmented loop [x; x_k|k-1]: x_{k+1} = A z + B u, u = -K_loop z
  Eigen::MatrixXd A, B, K_loop;
};
LqgAnalysis AnalyseLqg(const KalmanDesign& filter, const Gain& K);

}  // namespace cpdip
