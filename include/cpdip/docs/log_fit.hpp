#pragma once
// `cpdip identify --log` / `--csv`: a fit of rig keys to a logged run, as
// JSON and as text (docs/identification.md).

#include <nlohmann/json.hpp>

#include <string>

#include "cpdip/ident/log_fit.hpp"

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

}  // namespace cpdip::docs
