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
/// Fig 3's test: {"x", "th1", "th2", "at_s", "as_paper"}, the sign ("+", "-",
/// "0") of each coordinate's change from x0 in the state x at time t, and
/// whether they are the paper's (+, +, -).
nlohmann::json MovementJson(const State& x, const State& x0, double t);
/// MovementJson of the last sample at most 50 ms in (a run that fell sooner:
/// its last); null for a run without samples.
nlohmann::json FirstMovement(const std::vector<Sample>& trajectory, const State& x0);
/// DIR/trajectory.csv (t,x,th1,th2,xd,th1d,th2d,u, then the measured and the
/// estimated signals) and DIR/summary.json; throws InputError if it cannot.
void WriteRunFiles(const std::string& dir, const SimulationResult& r,
                   const nlohmann::json& summary);

}  // namespace cpdip::cli
