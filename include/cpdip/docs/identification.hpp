#pragma once
// A swing fit as JSON and as text, for `cpdip identify` and `cpdip reproduce`.

#include <nlohmann/json.hpp>

#include <string>

#include "cpdip/ident/pendulum_fit.hpp"

namespace cpdip::docs {

/// {"J", "b", "J_ci", "b_ci", "rms_residual_rad", "iterations", "theta0_rad",
///  "omega0_rad_s", "theta0_ci", "omega0_ci", "offset_rad", "offset_ci",
///  "natural_frequency_rad_s",
///  "decay_rate_per_s", "converged", "mass_kg", "com_m", "gravity_m_per_s2", ...}
nlohmann::json FitJson(const PendulumFit& fit, const PendulumFitOptions& options);

/// The estimates with their intervals, one per line.
std::string FitText(const PendulumFit& fit, const PendulumFitOptions& options);

}  // namespace cpdip::docs
