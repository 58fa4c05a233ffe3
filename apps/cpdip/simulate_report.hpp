#pragma once
// A simulation's summary (JSON and text) and its files, shared by
// `cpdip simulate`, `cpdip batch` and the simulation stage of `reproduce`.

#include <nlohmann/json.hpp>

#include <string>

#include "cpdip/io/scenario_file.hpp"

namespace cpdip::cli {

/// {"scenario", "fell", "fell_at_s", "fell_reason", "ranges": {"x_mm", "th1_deg",
///  "th2_deg", "u_v"}, "rms": {...}, "settling_time_s", "saturated_fraction",
///  "duration_s", "samples", "gain", "assumptions"}
nlohmann::json SummaryJson(const Scenario& s, const SimulationResult& r);
std::string SummaryText(const nlohmann::json& summary);
/// DIR/trajectory.csv (t,x,th1,th2,xd,th1d,th2d,u, then the measured and the
/// estimated signals) and DIR/summary.json; throws InputError if it cannot.
void WriteRunFiles(const std::string& dir, const SimulationResult& r,
                   const nlohmann::json& summary);

}  // namespace cpdip::cli
