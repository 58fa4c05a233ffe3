#pragma once
// `cpdip kalman`: the steady-state Kalman filter of the sampled rig and the
// LQG loop with a gain, as JSON and text (docs/estimation.md).

#include <nlohmann/json.hpp>

#include <optional>
#include <string>

#include "cpdip/control/kalman.hpp"

namespace cpdip::docs {

struct KalmanRequest {
  Rig rig = DefaultRig();
  double period_s = 1e-3;
  std::optional<Eigen::Matrix<double, 6, 1>> process_noise;  ///< diag W; absent: the default
  std::optional<Eigen::Vector3d> measurement_noise;          ///< diag V; absent: the default
  std::optional<Gain> gain;  ///< the LQG's K; absent: the paper's eq 31
};

struct KalmanOutcome {
  KalmanDesign filter;
  LqgAnalysis lqg;
  Gain K = Gain::Zero();
  std::vector<std::string> assumptions;  ///< where W, V and K came from
};

/// Validates (InputError naming the option: a period not in (0, 1] s, a
/// noise not finite or negative, V not > 0) and designs.
KalmanOutcome DesignKalmanFor(const KalmanRequest& request);
/// {"Ad", "Bd", "C", "W", "V", "L", "P", "estimator_poles",
/// "closed_loop_poles", "margins", ...}: the poles in the z-plane as {"re",
/// "im", "damping", "wn"}, the closed loop's those of u_k = -K x_k|k.
nlohmann::json KalmanJson(const KalmanOutcome& outcome);
std::string KalmanText(const KalmanOutcome& outcome);

}  // namespace cpdip::docs
