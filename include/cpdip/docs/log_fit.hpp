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

/// The end of the simulation CalibrationJson runs for `run`: its last
/// logged period's time plus one period (the duration to resolve the run's
/// scenario for).
double CalibrationDuration(const RunRecord& run);

/// The loop closed again (`identify --scenario`): the run's ranges and RMS
/// as logged, and as the run's scenario `sc` (resolved for
/// CalibrationDuration(run); `scenario_file` names it) simulated on the
/// start rig and on the fitted one predicts them (the run's controller, the
/// plant replaced), each against the logged; and the gain designed on the
/// fitted rig as `cpdip lqr --params FITTED --discrete` designs it. Like
/// with like: the simulation starts at t = 0 as the run did, and its ranges
/// are of the encoders' readings over the logged stretch's periods, so a
/// simulated run calibrated on its own rig has no error. InputError when
/// the log's period is not the scenario's.
/// {"scenario", "duration_s", "window_s": [from, to], "ranges", "rms":
///  {"logged", "start", "fitted"}: {"x_mm", "th1_deg", "th2_deg"} (null: the
///  simulation fell before the stretch began), "width_error", "rms_error":
///  {"start", "fitted"}, "fell": {"start", "fitted"}, "spread": {"draws",
///  "fell", "width", "width_error", "rms": {"x_mm", ...}: [least, most]},
///  "gain": {"fitted", "start", "design", "on_the_fitted_rig"}}
nlohmann::json CalibrationJson(const Scenario& sc, const std::string& scenario_file,
                               const RunRecord& run, const Rig& start, const LogFit& fit);

/// How many rigs CalibrationJson draws from a fit's intervals.
inline constexpr int kCalibrationDraws = 8;
std::string CalibrationText(const nlohmann::json& calibration);

}  // namespace cpdip::docs
