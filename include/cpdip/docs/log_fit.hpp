#pragma once
// `cpdip identify --log` / `--csv`: a fit of rig keys to a logged run, as
// JSON and as text (docs/identification.md).

#include <nlohmann/json.hpp>

#include <string>

#include "cpdip/ident/log_fit.hpp"
#include "cpdip/io/scenario_file.hpp"

namespace cpdip::docs {

/// {"fitted": {KEY: {"value", "ci95": [lo, hi], "start", "std_error"}},
///  "correlation": {"keys", "matrix"}, "indistinguishable": [[a, b]],
///  "residual_rms": {"x", "th1", "th2"}, "residual_lag1": {...},
///  "interval_inflation", "periods", "windows", "iterations", "converged",
///  "delay_scan": [{"periods", "cost"}], "method", "source", "skipped_periods"}
nlohmann::json LogFitJson(const LogFit& fit, const std::string& source, std::size_t skipped);
std::string LogFitText(const LogFit& fit, const std::string& source, std::size_t skipped);

/// The assumption line of a fitted rig file: from which run, which keys, how.
std::string LogFitAssumption(const LogFit& fit, const std::string& source);

/// The loop closed again (`identify --scenario`): the run's ranges as
/// logged, and as the run's scenario `sc` (resolved for the run's
/// duration; `scenario_file` names it) simulated on the start rig and on
/// the fitted one predicts them (the run's controller, the plant replaced),
/// each channel's range's width against the logged; and the gain designed
/// on the fitted rig as `cpdip lqr --params FITTED --discrete` designs it.
/// {"scenario", "duration_s", "ranges": {"logged", "start", "fitted"}:
///  {"x_mm", "th1_deg", "th2_deg"}, "width_error": {"start", "fitted"},
///  "fell": {"start", "fitted"}, "gain": {"fitted", "start", "design"}}
nlohmann::json CalibrationJson(const Scenario& sc, const std::string& scenario_file,
                               const RunRecord& run, const Rig& start, const Rig& fitted);
std::string CalibrationText(const nlohmann::json& calibration);

}  // namespace cpdip::docs
