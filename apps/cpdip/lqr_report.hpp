#pragma once
// LQR designs and their analysis as JSON and text, shared by `cpdip lqr` and
// the controller stage of `cpdip reproduce`.

#include <nlohmann/json.hpp>

#include <Eigen/Core>
#include <optional>
#include <string>

#include "cpdip/model/rig.hpp"

namespace cpdip::cli {

/// A linear plant for design: its A, B, the coordinates its K is in, and the
/// map to mechanical coordinates (x_mech = to_mechanical x_model).
struct DesignModel {
  std::string name;  ///< "el", "paper-circuit", "exact-circuit"
  Eigen::MatrixXd A, B, to_mechanical;
};
/// Throws InputError for an unknown name.
DesignModel MakeDesignModel(const Rig& rig, const std::string& name);

struct DesignRequest {
  Eigen::MatrixXd Q, R;
  bool discrete = false;
  double period_s = 1e-3;
  std::optional<Eigen::MatrixXd> given_gain;  ///< analyse this K instead of designing
  Eigen::VectorXd x0;                         ///< for the cost-to-go, model coordinates
};

/// Designs (or takes) K and analyses it; the JSON follows the `cpdip lqr`
/// contract: K, P, Q, R, closed_loop_eigenvalues, care_residual, margins, ...
nlohmann::json DesignAndAnalyse(const DesignModel& model, const DesignRequest& request);

/// A readable report of that JSON.
std::string DesignText(const nlohmann::json& design);

}  // namespace cpdip::cli
