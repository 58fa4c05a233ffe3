#pragma once
/// @file
/// The rig from its own runs (issue 39, docs/identification.md): chosen rig
/// keys fitted to a logged run's counts under its logged commands.
///
/// Method: multiple shooting. The run is cut into windows (0.25 s by
/// default); each window starts from a state of its own, a free parameter
/// started at the logged estimate, and is simulated open loop under the
/// logged commands (RK4, the drive's lag and dead time, the rail's Coulomb
/// friction smoothed as Fc tanh(xd / 1 mm/s)); the residuals are the logged
/// positions less the simulated ones, each channel over its noise. The rig
/// is unstable, so a single simulation over the whole run diverges from the
/// log within a second whatever the keys; over a window of a quarter second
/// the upright's fastest unstable pole (24.3 /s on the built-in rig) grows an
/// error of the start by e^6 (about 400) at most, against e^24 over a
/// second, so that every window's residuals change smoothly with its start
/// and the keys and the fit does not diverge with the rig. The windows' states and the keys are
/// solved together by Levenberg-Marquardt (Ceres, automatic derivatives; the
/// windows' states eliminated by a Schur complement; each window's start
/// fitted alone first; the keys' bounds by an active set). The dead time is
/// found by a walk over whole periods, the rest continuously; the dead
/// time's interval is the periods the scan's likelihood ratio cannot rule
/// out, and the other keys' intervals are joined over them.

#include <Eigen/Core>

#include <optional>
#include <string>
#include <vector>

#include "cpdip/core/types.hpp"
#include "cpdip/model/rig.hpp"

namespace cpdip {

/// A run as the controller saw it: each period's reading and the command it
/// wrote (applied from that period on, before the drive's dead time).
struct RunRecord {
  std::string source;                     ///< the file, for messages
  double period_s = 1e-3;                 ///< Ts
  std::vector<double> t_s;                ///< each period's time
  std::vector<double> u_v;                ///< the command written in that period, V
  std::vector<Eigen::Vector3d> measured;  ///< x, th1, th2 as read (m, rad)
  std::vector<State> estimate;            ///< the controller's estimate (the windows' starts)
  /// each period's reading new (a real-time run's measurement that came
  /// late is not: the controller predicted it); empty: all are. The fit
  /// takes a stale reading as a missing one.
  std::vector<bool> fresh;
  std::size_t size() const { return t_s.size(); }
  bool Fresh(std::size_t k) const { return fresh.empty() || fresh[k]; }
};

/// The rig keys FitLog can fit (the ones the model of the counts has), in
/// the schema's spelling: actuator.delay_s among them (scanned).
const std::vector<std::string>& FittableKeys();

struct LogFitOptions {
  std::vector<std::string> keys;  ///< to fit; each one of FittableKeys()
  double window_s = 0.25;         ///< each window's length, s
  int max_delay_periods = 10;     ///< the scan's range for actuator.delay_s: 0 .. this
  int max_iterations = 50;        ///< Levenberg-Marquardt's
  int substeps = 1;               ///< RK4 steps per period in the fit's model
  int threads = 2;
  /// also simulate each window on the fitted and on the start rig (LogFit::series)
  bool series = false;
};

struct FittedKey {
  std::string key;
  double start = 0.0;  ///< the rig's value the fit started from
  double value = 0.0;
  /// from the Jacobian at the optimum (the keys' block of the inverse of
  /// J'J, the windows' states eliminated), scaled by the residuals' variance
  /// and widened for their autocorrelation (1 + 2 sum rho_k, summed while positive)
  double std_error = 0.0;
  /// value -+ 1.96 std_error, joined over every dead time the scan cannot
  /// rule out; the delay's: the whole periods whose likelihood ratio to the
  /// best is within chi-square's 95% point (3.84)
  double ci95_lo = 0.0, ci95_hi = 0.0;
  /// the fit ended with the key held at its lower bound (a friction at 0,
  /// say: the run asks for less than none); its interval then starts at
  /// the bound
  bool at_bound = false;
};

/// Each fitted period's reading as the model predicts it: each window
/// simulated from its own start under the logged commands, as the fit's
/// residuals are (a window's first period is its start's).
struct LogFitSeries {
  std::vector<std::size_t> period;  ///< the run's period (RunRecord's index)
  std::vector<int> window;          ///< which window (0 ..)
  /// the reading on the fitted rig, from the window's fitted start (m, rad, rad);
  /// the logged reading less it is the fit's residual
  std::vector<Eigen::Vector3d> fitted;
  /// on the start rig, each window's start fitted alone under it (the
  /// start rig at its best over the same windows)
  std::vector<Eigen::Vector3d> start;
};

struct LogFit {
  std::vector<FittedKey> fitted;  ///< in the order asked
  Rig rig;                        ///< the start rig with the fitted values
  /// the scan's cost per delay (periods 0 ..) when actuator.delay_s is
  /// fitted; NaN at a delay the scan's walk did not reach
  std::vector<double> delay_costs;
  Eigen::MatrixXd correlation;  ///< of the continuous keys, in the order asked (delay left out)
  /// pairs |correlation| > 0.99: a pair this log cannot tell apart
  std::vector<std::pair<std::string, std::string>> indistinguishable;
  Eigen::Vector3d residual_rms = Eigen::Vector3d::Zero();  ///< m, rad, rad
  /// each channel's residuals' autocorrelation at one period (0 for white
  /// residuals), and the factor the intervals were widened by for it
  Eigen::Vector3d residual_lag1 = Eigen::Vector3d::Zero();
  double interval_inflation = 1.0;
  std::size_t periods = 0;  ///< the readings fitted: the windows' new ones
  int windows = 0;
  int iterations = 0;
  bool converged = false;
  std::string method;   ///< a sentence
  LogFitSeries series;  ///< when LogFitOptions::series; else empty
};

/// Fits `options.keys` of `start` to `run`. InputError for a key that is not
/// in the schema or not in the model, a window longer than the run, a run
/// too short for one window, or keys the run cannot identify (named).
LogFit FitLog(const Rig& start, const RunRecord& run, const LogFitOptions& options);

}  // namespace cpdip
