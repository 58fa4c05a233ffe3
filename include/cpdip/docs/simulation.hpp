#pragma once
// A simulation's summary (JSON and text) and its files, shared by
// `cpdip simulate`, `cpdip batch` and the simulation stage of `reproduce`.

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "cpdip/io/scenario_file.hpp"

namespace cpdip::docs {

/// A swing-up's end judged as `roa` judges a catch: both links within 1 deg
/// of upright (|th1|, |th1 + th2|) and the cart within 5 cm of the rail's
/// centre, at state x (the true state in a simulation, the estimate on a rig).
bool SwingupBalancedAt(const State& x);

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

/// A batch, as `cpdip batch` and cpdip.batch make it: every initial angle
/// pair th1 x th2 (rad) for each gain, the rest of the scenario as it stands
/// (its rig, drive, noise, x0's other components).
struct BatchRequest {
  Scenario scenario;             ///< the rig already replaced (ReplaceRig) by the front
  std::vector<double> th1, th2;  ///< rad, at least one each
  std::vector<Gain> gains;       ///< empty: the scenario's own
  int threads = 0;               ///< 0: all cores
  /// how the front names the gains in the assumptions ("--gains", "gains")
  std::string gains_name = "--gains";
};
struct BatchAnswer {
  /// each run's summary (SummaryJson on what that run used: its gain, its
  /// switch-on, its assumptions) with "gain_index", "th1_0", "th2_0"; runs
  /// skipped by a stop are left out
  nlohmann::json runs = nlohmann::json::array();
  std::vector<int> gain_index;       ///< per run kept
  std::vector<double> th1_0, th2_0;  ///< per run kept, rad
  std::vector<bool> fell;            ///< per run kept
  int fell_count = 0;
  std::size_t skipped = 0;  ///< runs not run (a stop); the answer is partial
  std::size_t total = 0;    ///< runs asked for
  std::size_t gains = 0;    ///< gains in the grid
};
/// The runs' configurations, in the order gain, th1, th2 (what RunBatch
/// simulates; the front counts them for its progress).
std::vector<SimulationConfig> BatchConfigs(const BatchRequest& request);
/// Runs the grid with SimulateBatch (InputError naming a bad request).
BatchAnswer RunBatch(const BatchRequest& request, const BatchControl& control = {});

}  // namespace cpdip::docs
