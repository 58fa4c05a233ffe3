#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <utility>

#include "cpdip/control/design.hpp"
#include "cpdip/control/lqr.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/io/scenario_file.hpp"
#include "cpdip/paper/presets.hpp"
#include "cpdip/swingup/setup.hpp"
#include "scenario_schema.hpp"
#include "schema.hpp"
#include "toml_input.hpp"

// A scenario as read made into the run: the gain designed, the swing-up
// planned, the excitation sampled, the whole configuration checked, the
// assumptions said; and the presets and the fronts' overrides, which change
// a scenario the same way. Every refusal is blamed on the line of the key
// whose value a check names (InputError::subject), not on its message's words.

namespace cpdip {

namespace {
// the drive the scenario runs, in place of the line that said another
void RefreshDriveAssumption(Scenario& s) {
  if (s.own_assumptions) return;  // the file's own words stand
  const auto at = std::find_if(s.assumptions.begin(), s.assumptions.end(),
                               [](const std::string& a) { return a.starts_with("actuator"); });
  if (at != s.assumptions.end()) {
    *at = DriveAssumption(s.config);
  } else {
    s.assumptions.push_back(DriveAssumption(s.config));
  }
}
}  // namespace

Scenario PresetScenario(const std::string& name) { return PresetScenario(name, DefaultRig()); }

Scenario PresetScenario(const std::string& name, const Rig& rig, bool plan) {
  Scenario s;
  s.config = Preset(name, rig, plan);
  s.name = name;
  s.preset = name;
  s.assumptions = PresetAssumptions(name);
  RefreshDriveAssumption(s);
  if (name == "swingup") s.swingup.emplace();  // Preset's spec: the defaults
  return s;
}

void ReplaceRig(Scenario& s, const Rig& rig) {
  s.config.rig = rig;
  if (s.swingup) swingup::ReplanSwingup(s.config, *s.swingup);
  RefreshDriveAssumption(s);
}

void ApplyOverrides(Scenario& s, const ScenarioOverrides& o) {
  if (o.gain) {
    if (!AllFinite(*o.gain))
      throw InputError(fmt::format("{}: expected 6 finite numbers", o.gain_name));
    s.config.controller.K = *o.gain;
    s.design.reset();
    std::erase_if(s.assumptions, [](const std::string& a) { return a.starts_with("gain"); });
    s.assumptions.push_back(fmt::format("gain: from {}", o.gain_name));
  }
  if (o.x0) {
    if (!AllFinite(*o.x0))
      throw InputError(fmt::format("{}: expected 6 finite numbers", o.x0_name));
    s.config.x0 = *o.x0;
    std::erase_if(s.assumptions, [](const std::string& a) { return a.starts_with("switch-on"); });
    s.assumptions.push_back(fmt::format("switch-on at {}", o.x0_name));
  }
  if (o.duration_s) {
    const double d = *o.duration_s;
    if (!(d > 0.0) || !std::isfinite(d)) {
      throw InputError(fmt::format("{} {}: expected a finite duration > 0 s", o.duration_name, d));
    }
    s.config.duration_s = d;
  }
  if (o.estimator) {
    s.config.controller.estimator = *o.estimator;
    std::erase_if(s.assumptions, [](const std::string& a) { return a.starts_with("estimator"); });
    if (*o.estimator != EstimatorKind::kFilters && !o.ideal && !s.config.ideal) {
      s.assumptions.push_back(
          fmt::format("estimator: {} (from {})", ToString(*o.estimator), o.estimator_name));
    }
  }
  if (o.ideal) {
    s.config.ideal = true;
    s.config.substeps = 4;
    s.assumptions.push_back(
        fmt::format("{}: exact full-state feedback, no sensors, filters, saturation or disturbance",
                    o.ideal_name));
  }
}

namespace {

// The preset's assumptions by topic: when the file changes what one says, it
// is replaced by a line saying so (an assumption never describes a value the
// run does not use).
void RefreshAssumptions(Scenario& s, const SimulationConfig& preset, bool designed) {
  const SimulationConfig& c = s.config;
  const auto replace = [&s](std::string_view topic, std::string text) {
    std::erase_if(s.assumptions, [&](const std::string& a) { return a.starts_with(topic); });
    s.assumptions.push_back(std::move(text));
  };
  if (designed) {
    const ControllerDesignSpec& d = *s.design;
    replace("gain", fmt::format("gain: LQR on the {} model{}{}", d.model,
                                d.discrete ? ", discrete" : "", d.bryson ? ", Bryson's rule" : ""));
  } else if (c.controller.K != preset.controller.K) {
    replace("gain", "gain: given in the scenario");
  }
  if (c.x0 != preset.x0) replace("switch-on", "switch-on at the scenario's initial_state");
  if (c.noise_variance != preset.noise_variance) {
    replace("noise",
            fmt::format("noise variances {}, {}, {} (the scenario's)",
                        FormatNumber(c.noise_variance[0]), FormatNumber(c.noise_variance[1]),
                        FormatNumber(c.noise_variance[2])));
  }
  if (c.drive_delay_s != preset.drive_delay_s) {
    std::erase_if(s.assumptions, [](const std::string& x) { return x.starts_with("drive delay"); });
    if (c.drive_delay_s > 0.0) {
      s.assumptions.push_back(fmt::format(
          "drive delay {} s: the drive applies each command this much later (the scenario's)",
          FormatNumber(c.drive_delay_s)));
    }
  }
  if (c.command_noise_v != preset.command_noise_v) {
    std::erase_if(s.assumptions,
                  [](const std::string& x) { return x.starts_with("command noise"); });
    if (c.command_noise_v > 0.0) {
      s.assumptions.push_back(fmt::format(
          "command noise {} V (standard deviation) on the drive's input (the scenario's)",
          FormatNumber(c.command_noise_v)));
    }
  }
  if (c.controller.estimator != preset.controller.estimator ||
      c.controller.process_noise != preset.controller.process_noise ||
      c.controller.measurement_noise != preset.controller.measurement_noise) {
    if (c.controller.estimator == EstimatorKind::kFilters || c.ideal) {
      // (the ideal loop reads the exact state: no estimator runs)
      std::erase_if(s.assumptions, [](const std::string& x) { return x.starts_with("estimator"); });
    } else {
      replace("estimator",
              fmt::format("estimator: {}, W {}, V {} (the scenario's)",
                          ToString(c.controller.estimator),
                          c.controller.process_noise ? "given" : "the default",
                          c.controller.measurement_noise ? "given" : "from the noise"));
    }
  }
  const TestSignal &a = c.controller.test_signal, &b = preset.controller.test_signal;
  if (a.impulse_amplitude_v != b.impulse_amplitude_v || a.impulse_period_s != b.impulse_period_s ||
      a.impulse_width_s != b.impulse_width_s || a.impulse_start_s != b.impulse_start_s) {
    if (a.impulse_amplitude_v == 0.0) {
      std::erase_if(s.assumptions, [](const std::string& x) { return x.starts_with("impulses"); });
    } else {
      replace("impulses",
              fmt::format("impulses of {} V for {} s every {} s from t = {} s, added "
                          "to the command (the scenario's)",
                          FormatNumber(a.impulse_amplitude_v), FormatNumber(a.impulse_width_s),
                          FormatNumber(a.impulse_period_s), FormatNumber(a.impulse_start_s)));
    }
  }
}

}  // namespace

namespace {

// the scenario key that sets each value a check may name (InputError::
// subject): SimulationConfig's, ControllerParams' and ExcitationSpec's members
struct Blame {
  std::string_view subject, key;
};
constexpr Blame kSimulationKeys[] = {
    {"filters.cart_cutoff_hz", "controller.cart_cutoff"},
    {"filters.link_cutoff_hz", "controller.link_cutoff"},
    {"filters.damping", "controller.damping"},
    {"computation_delay_s", "computation_delay"},
    {"drive_delay_s", "drive_delay"},
    {"command_noise_v", "noise.command"},
    {"replanning.interval_s", "swingup.replan_interval"},
    {"replanning.latency_s", "swingup.replan_latency"},
    {"duration_s", "duration"},
    {"controller.period_s", "period"},
};
constexpr Blame kExcitationKeys[] = {
    {"amplitude_v", "excitation.amplitude_v"},
    {"f0_hz", "excitation.band_hz"},
    {"start_s", "excitation.start_s"},
    {"duration_s", "excitation.duration_s"},
};

class Resolver {
 public:
  explicit Resolver(const ScenarioRead& read) : read_(read) {}

  // "FILE:LINE" of the first of `keys` the file gave, else the file's name
  std::string Where(std::initializer_list<std::string_view> keys) const {
    for (const std::string_view key : keys) {
      if (const auto it = read_.where.find(std::string(key)); it != read_.where.end()) {
        return it->second;
      }
    }
    return read_.source;
  }
  // the key a check's subject names, among `blames`; "" for none
  template <std::size_t N>
  static std::string_view KeyOf(const InputError& e, const Blame (&blames)[N]) {
    for (const Blame& b : blames) {
      if (b.subject == e.subject()) return b.key;
    }
    return {};
  }
  void Add(std::string where, std::string_view what) {
    errors_.push_back(fmt::format("{}: {}", where, what));
  }
  bool ok() const { return errors_.empty(); }
  void Throw() const { io_detail::ThrowSorted(errors_, read_.source); }

 private:
  const ScenarioRead& read_;
  std::vector<std::string> errors_;
};

}  // namespace

Scenario ResolveScenario(ScenarioRead read) {
  Resolver r(read);
  Scenario& s = read.scenario;
  const std::set<std::string>& given = read.given;

  // the gain, from the design's weights (Bryson's errors or Q and R)
  bool designed = false;
  if (read.designs && s.design) {
    ControllerDesignSpec& d = *s.design;
    Eigen::MatrixXd q = d.q.asDiagonal(), rr = Eigen::MatrixXd::Constant(1, 1, d.r);
    bool weights = true;
    if (d.bryson) {
      try {
        const BrysonWeights w = Bryson(*d.bryson, d.umax);
        q = w.Q;
        rr = w.R;
      } catch (const InputError& e) {
        r.Add(fmt::format("{}: controller.bryson", r.Where({"controller.bryson"})), e.what());
        weights = false;
      }
    }
    if (weights) {
      try {
        const std::optional<ActuatorModel> drive =
            d.actuator.empty() ? std::nullopt
                               : std::optional<ActuatorModel>(
                                     ParseActuatorModel(d.actuator, "controller.actuator"));
        s.config.controller.K = DesignGain(s.config.rig, d.model, q, rr, d.discrete,
                                           s.config.controller.period_s, drive);
        designed = true;
        // a running loop's Q and R are designed the same way (docs/tuning.md)
        TuningSettings& t = s.config.tuning;
        t.design_model = d.model;
        t.design_drive = drive;
        if (q.rows() == 6) t.q = Eigen::Matrix<double, 6, 1>(q.diagonal());
        t.r = rr(0, 0);
      } catch (const InputError& e) {
        r.Add(fmt::format("{}: [controller]", r.Where({"[controller]"})), e.what());
      }
    }
  }
  if (!s.own_assumptions) {
    RefreshAssumptions(s, read.preset, designed);
    RefreshDriveAssumption(s);
  }

  // a swing-up: any [swingup] key (their set makes the spec), or the
  // preset; the plan for the final rig and spec, the start hanging and the
  // duration T + settle unless the file gives them (the preset's own plan
  // stands when the file changes neither its rig nor its spec)
  const bool replan = given.count("rig") > 0 ||
                      std::any_of(given.begin(), given.end(),
                                  [](const std::string& k) { return k.starts_with("swingup."); });
  // what is checked without the plan first (a replan's interval and
  // latency in whole periods), so that a file wrong there is told so
  // without an IPOPT solve
  if (s.swingup && r.ok() && s.swingup->replan_interval_s > 0.0) {
    try {
      Replanning{s.swingup->replan_interval_s, s.swingup->replan_latency_s, {}}.InPeriods(
          s.config.controller.period_s);
    } catch (const InputError& e) {
      r.Add(r.Where({Resolver::KeyOf(e, kSimulationKeys), "[swingup]"}), e.what());
    }
  }
  if (s.swingup && r.ok() && (replan || !s.config.controller.tracking)) {
    try {
      swingup::SwingupBuild b = swingup::BuildSwingup(s.config.rig, *s.swingup);
      swingup::UseSwingup(s.config, *s.swingup, b);
      if (!given.count("initial_state")) s.config.x0 = b.plan.x.front();
      if (!given.count("duration")) s.config.duration_s = b.plan.duration_s + s.swingup->settle_s;
    } catch (const InputError& e) {
      r.Add(fmt::format("{}: [swingup]", r.Where({"[swingup]"})), e.what());
    }
  }

  // an [excitation]: sampled at the run's period (its keys' errors on their lines)
  if (s.excitation && r.ok()) {
    try {
      s.config.controller.test_signal.excitation =
          MakeExcitation(*s.excitation, s.config.controller.period_s);
    } catch (const InputError& e) {
      r.Add(r.Where({Resolver::KeyOf(e, kExcitationKeys), "[excitation]"}), e.what());
    }
  }

  // what no single key can see: the configuration as a whole, blamed on the
  // key that set the value at fault (else the period's or the duration's)
  if (r.ok()) {
    try {
      ValidateSimulation(s.config);
    } catch (const InputError& e) {
      r.Add(r.Where({Resolver::KeyOf(e, kSimulationKeys), "period", "duration"}), e.what());
    }
  }
  r.Throw();
  return std::move(s);
}

Scenario ParseScenario(std::string_view text, std::string_view source,
                       const std::filesystem::path& base_dir) {
  return ResolveScenario(ReadScenario(text, source, base_dir));
}

Scenario LoadScenarioFile(const std::filesystem::path& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw InputError(fmt::format("{}: is a directory, not a scenario file", path.string()));
  }
  return ParseScenario(io_detail::ReadText(path, "scenario"), path.string(), path.parent_path());
}

}  // namespace cpdip
