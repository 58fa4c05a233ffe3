#pragma once
/// @file
/// Scenario files: one simulated experiment in TOML.
///
/// One table, ScenarioSchema(), lists every key with its section, unit,
/// meaning and valid range; the parser (file:line errors, did-you-mean hints,
/// range checks), the commented printer of `cpdip scenario` and
/// docs/scenario-files.md all follow it. Every key is optional; absent keys
/// keep the preset's value (fig6's when there is no `preset`). A short file:
///
/// ```toml
/// preset = "fig7"
/// duration = 10.0                 # s
/// initial_state = [0, 0.03, -0.01, 0, 0, 0]
/// [controller]
/// model = "el"                    # an LQR design in place of the preset's gain
/// q = [10, 100, 2500, 0, 0.1, 0.1]
/// r = 0.01
/// discrete = true
/// ```
///
/// `cpdip scenario --preset NAME` prints every key with the preset's values;
/// run with `cpdip simulate FILE`, that file gives exactly the preset's result.

#include <Eigen/Core>
#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "cpdip/core/schema.hpp"
#include "cpdip/sim/simulator.hpp"
#include "cpdip/swingup/setup.hpp"

namespace cpdip {

/// A scenario's LQR design ([controller] model, q, r or bryson and umax,
/// discrete): the gain the run uses is designed from it.
struct ControllerDesignSpec {
  std::string model = "el";                   ///< "el", "paper-circuit", "exact-circuit"
  Eigen::VectorXd q;                          ///< diagonal of Q (6), unless Bryson's rule
  double r = 0.01;                            ///< R
  std::optional<std::vector<double>> bryson;  ///< largest errors (inf: no weight)
  double umax = 10.0;                         ///< Bryson's largest input, V
  bool discrete = false;                      ///< dlqr on the ZOH plant at the period
  std::string actuator;  ///< "force", "speed": the drive folded into the model; "": 1 V = 1 N
};

struct Scenario {
  std::string name;
  std::string preset;  ///< the preset it starts from ("" none)
  std::string rig;     ///< the rig file as written in the scenario ("" the built-in rig)
  SimulationConfig config;
  std::optional<ControllerDesignSpec> design;  ///< set when [controller] designs the gain
  /// set when the run is a swing-up from hanging ([swingup], the swingup
  /// preset): config.controller.tracking is this spec's plan for config.rig
  std::optional<swingup::SwingupSpec> swingup;
  /// set when the scenario has an [excitation]: config.controller.
  /// test_signal.excitation is it sampled at the period
  std::optional<ExcitationSpec> excitation;
  std::vector<std::string> assumptions;
  bool own_assumptions = false;  ///< the file's `assumptions` key replaced them
};

/// The built-in preset as a Scenario (config, name, assumptions).
Scenario PresetScenario(const std::string& name);
/// The preset on `rig` (ReplaceRig's result without planning for the
/// built-in rig first).
Scenario PresetScenario(const std::string& name, const Rig& rig, bool plan = true);

/// A new rig for a scenario (`--params`): a swing-up's plan and gains are
/// made again for it with the scenario's spec (a plan is its rig's).
void ReplaceRig(Scenario& scenario, const Rig& rig);

/// What a front (the program's options, the Python module's arguments)
/// changes in a scenario before it runs; each absent or false changes nothing.
struct ScenarioOverrides {
  std::optional<Gain> gain;                ///< u = -K (x - x_ref): replaces the designed or given K
  std::optional<State> x0;                 ///< the switch-on state
  std::optional<double> duration_s;        ///< the run's length, s (finite, > 0)
  bool ideal = false;                      ///< exact full-state feedback, no sensors or limits
  std::optional<EstimatorKind> estimator;  ///< the controller's estimator
  /// the names the messages give each override ("--gain" for the program,
  /// "gain" for Python)
  std::string gain_name = "--gain", x0_name = "--x0", duration_name = "--duration",
              ideal_name = "--ideal", estimator_name = "--estimator";
};
/// Applies `o` to `s`, its assumptions saying so (as `cpdip simulate` prints
/// them); InputError naming the override for a duration that is not finite
/// and positive or a state or gain that is not finite.
void ApplyOverrides(Scenario& s, const ScenarioOverrides& o);

/// A scenario file as read, before anything is computed from it: every key's
/// value set on the preset and the rig (a design's weights, not its gain; a
/// swing-up's spec, not its plan; an excitation's spec, not its samples).
struct ScenarioRead {
  Scenario scenario;
  SimulationConfig preset;      ///< the preset's configuration, before the file's keys
  std::set<std::string> given;  ///< the keys the file set, "controller.q", "duration", "rig"
  /// "FILE:LINE" of every key the file holds ("controller.q") and of its
  /// tables ("[swingup]"), for the messages of the resolve step
  std::map<std::string, std::string> where;
  bool designs = false;  ///< [controller] designs the gain (a design key, or an empty table)
  std::string source;    ///< the file's name in messages
};

/// Reads scenario text: TOML, every key's type and range, the preset, the
/// rig file, the keys that exclude each other. `source` names it in messages,
/// `base_dir` resolves a relative `rig` path. Throws InputError listing every
/// problem found, one `FILE:LINE: KEY = VALUE: expected WHAT` per line.
ScenarioRead ReadScenario(std::string_view text, std::string_view source,
                          const std::filesystem::path& base_dir);

/// The run a scenario read makes: the gain designed, the swing-up planned
/// (an IPOPT solve), the excitation sampled, the configuration checked as a
/// whole (ValidateSimulation), the assumptions said. A refusal is blamed on
/// the line of the key that set the value at fault (InputError::subject).
Scenario ResolveScenario(ScenarioRead read);

/// ResolveScenario(ReadScenario(text, source, base_dir)).
Scenario ParseScenario(std::string_view text, std::string_view source,
                       const std::filesystem::path& base_dir);
Scenario LoadScenarioFile(const std::filesystem::path& path);

/// The scenario as a TOML scenario file with every key: ParseScenario reads it
/// back to the same configuration. With `commented`, each key is preceded by
/// its unit, meaning and range; keys that are absent (alternatives not in use,
/// values the rig or the fall limits give, the assumptions the other keys
/// imply) are written as comments with the value they take.
std::string FormatScenario(const Scenario& scenario, bool commented = true);

// ---------------------------------------------------------------------------
// The schema

/// A scenario key's value in its file form (core/schema.hpp).
using ScenarioValue = FieldValue;
using ScenarioKind = FieldKind;

/// One key of a scenario file: what it holds (core/schema.hpp; none is
/// required) and the Scenario members it reads and sets.
struct ScenarioField : FieldInfo {
  std::string_view section;  ///< "" for the root table
  /// The value to print; nullopt: the key is absent and is printed commented
  /// out, with `unset` and the value it takes then (`effective`).
  std::optional<ScenarioValue> (*get)(const Scenario&) = nullptr;
  void (*set)(Scenario&, const ScenarioValue&) = nullptr;
  std::string_view unset = {};  ///< what an absent key means, e.g. "2 x limits.rail"
  /// The value an absent key takes (shown in the comment); null: none to show.
  std::optional<ScenarioValue> (*effective)(const Scenario&) = nullptr;
  /// The file's unit is not the stored one (degrees): print the fewest digits
  /// that give back the stored value.
  bool converted = false;
};

/// One table of a scenario file; the root has an empty name.
struct ScenarioSection {
  std::string_view name;
  std::string_view meaning;
};

std::span<const ScenarioSection> ScenarioSections();
/// Every key, section by section in the order a scenario file prints them.
std::span<const ScenarioField> ScenarioSchema();
/// Human text for a key's valid values, e.g. "a finite number > 0 and <= 1e6 s"
/// (core/schema.hpp's DescribeRange).
inline std::string DescribeScenarioRange(const ScenarioField& field) {
  return DescribeRange(field);
}

}  // namespace cpdip
