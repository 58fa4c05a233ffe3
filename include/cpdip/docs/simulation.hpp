#pragma once
// A simulation's summary (JSON and text) and its files, shared by
// `cpdip simulate`, `cpdip batch` and the simulation stage of `reproduce`.

#include <nlohmann/json.hpp>

#include <string>

#include "cpdip/io/scenario_file.hpp"

namespace cpdip::docs {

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
/// A scenario's run and its summary, as `cpdip simulate` makes them.
struct ScenarioRun {
  SimulationResult result;
  nlohmann::json summary;  ///< SummaryJson, with "first_movement" and "caught"
};
/// Simulates `s` (Simulate) and makes its summary: SummaryJson, Fig 3's first
/// movement (the state at the last period at most 50 ms in; null for a run
/// that fell before its first) and "caught". `observer` (optional) sees each
/// period too (the live view).
ScenarioRun SimulateScenario(const Scenario& s, const PeriodObserver& observer = {});
/// DIR/trajectory.csv (t,x,th1,th2,xd,th1d,th2d,u, then the measured and the
/// estimated signals), the same as DIR/trajectory.mat (MATLAB's, by name) and
/// DIR/summary.json; throws InputError if it cannot.
void WriteRunFiles(const std::string& dir, const SimulationResult& r,
                   const nlohmann::json& summary);

}  // namespace cpdip::docs
