#pragma once
/// @file
/// The robustness benchmark (docs/reach.md): each criterion, a quantity of
/// the plant the controller was not designed for, swept over its range at N
/// points with the others nominal; a criterion's score is the fraction of
/// its runs caught (the executor's Criterion: caught and balanced at the
/// horizon). After the DFKI double_pendulum project's robustness leaderboard
/// (model parameters, damping, friction, noise, the torque's response and
/// delay over 21 values each), for a cart with two links.
///
/// The controller stays what the scenario designed (DesignedFor): its gain,
/// filters, plan and estimator are those of the nominal rig; only the plant
/// changes.

#include <functional>
#include <string>
#include <vector>

#include "cpdip/reach/reach.hpp"

namespace cpdip {

/// One criterion: what it changes and over which range.
struct RobustnessCriterion {
  std::string name;           ///< e.g. "cart.mass", "noise.measurement", "actuator.delay"
  std::string unit;           ///< of the values swept: "kg", "x Fig 7", "s", ...
  std::string meaning;        ///< one line: what a value means
  double lo = 0.0, hi = 0.0;  ///< the range swept, in `unit` (from the nominal)
  double nominal = 0.0;       ///< the scenario's own value, in `unit`
  /// the configuration with this criterion at `value` (the others nominal)
  std::function<void(SimulationConfig&, double)> apply;
  /// the value actually run for a requested one (a delay: whole periods)
  std::function<double(double)> snap;
};

/// Every criterion for `base` (ranges from its nominal values), in the
/// benchmark's order: the rig keys cart.mass, link1.mass, link2.mass,
/// link1.com, link2.com, link1.length (each +-25%), cart.friction,
/// cart.coulomb_friction, link1.friction, link2.friction (0 to a stated
/// physical maximum), noise.measurement (0 to 10x Fig 7's variance),
/// actuator.gain (0.5 to 1.5 of nominal), actuator.delay (0 to 20 ms, whole
/// periods), noise.command (white noise on the command, 0 to 1 V).
std::vector<RobustnessCriterion> RobustnessCriteria(const SimulationConfig& base);

/// The names of RobustnessCriteria, in order.
std::vector<std::string> RobustnessCriterionNames();

/// "a,b,c" into the criteria named (all of them for an empty text);
/// InputError naming `what`, the unknown name and the known ones.
std::vector<RobustnessCriterion> SelectCriteria(const SimulationConfig& base,
                                                const std::string& text,
                                                const std::string& what = "--criteria");

struct RobustnessScore {
  std::string name, unit, meaning;
  double nominal = 0.0;
  std::vector<double> values;     ///< the points run, lo .. hi
  std::vector<Verdict> verdicts;  ///< one per value
  long caught = 0, ran = 0;
  double score = 0.0;  ///< caught / ran (0 when none ran)
};

struct RobustnessResult {
  std::vector<RobustnessScore> criteria;
  double overall = 0.0;  ///< the mean of the scores
  bool partial = false;
};

/// The sweep: `points` values per criterion (2 to 1001), evenly from lo to
/// hi, every run through `executor` at once. Each run keeps the scenario's
/// noise realisation (its seed). InputError for points out of range or a
/// criterion whose range is empty or not finite.
RobustnessResult Robustness(const SimulationConfig& base,
                            const std::vector<RobustnessCriterion>& criteria, int points,
                            Executor& executor, const std::string& points_name = "--points");

}  // namespace cpdip
