#include "scenario_schema.hpp"

#include "cpdip/io/scenario_file.hpp"

#include <fmt/format.h>

#include <toml++/toml.h>
#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <set>
#include <sstream>

#include "cpdip/control/design.hpp"
#include "cpdip/control/kalman.hpp"
#include "cpdip/control/lqr.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/core/units.hpp"
#include "cpdip/io/rig_file.hpp"
#include "cpdip/paper/paper.hpp"
#include "cpdip/paper/presets.hpp"
#include "cpdip/swingup/setup.hpp"
#include "toml_input.hpp"

namespace cpdip {

namespace io_detail {

ControllerDesignSpec& Design(Scenario& s) {
  if (!s.design) {
    s.design.emplace();
    s.design->q = Eigen::Map<const Eigen::VectorXd>(paper::kQDiagonal.data(), 6);  // Section 3
    s.design->r = paper::kR;
  }
  return *s.design;
}

}  // namespace io_detail

namespace {

using io_detail::Design;
constexpr double kInf = std::numeric_limits<double>::infinity();

using V = ScenarioValue;
using io_detail::CommentBlock;
using io_detail::TomlFloat;
using io_detail::TomlString;
using Kind = ScenarioKind;

std::vector<double> ToList(const Eigen::VectorXd& v) { return {v.data(), v.data() + v.size()}; }
Eigen::VectorXd FromList(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

// builders for the table
ScenarioField Field(std::string_view section, std::string_view key, std::string_view unit,
                    std::string_view meaning, Kind kind) {
  ScenarioField f;
  f.required = false;  // every key of a scenario is optional
  f.section = section;
  f.key = key;
  f.unit = unit;
  f.meaning = meaning;
  f.kind = kind;
  return f;
}
ScenarioField Number(std::string_view section, std::string_view key, std::string_view unit,
                     std::string_view meaning, double min, bool min_open, double max) {
  ScenarioField f = Field(section, key, unit, meaning, Kind::kNumber);
  f.min = min;
  f.min_open = min_open;
  f.max = max;
  f.allow_inf = max == kInf;
  return f;
}
ScenarioField Vector(std::string_view section, std::string_view key, std::string_view unit,
                     std::string_view meaning, int size, double min, double max) {
  ScenarioField f = Field(section, key, unit, meaning, Kind::kVector);
  f.size = size;
  f.min = min;
  f.max = max;
  f.allow_inf = max == kInf;
  return f;
}

constexpr std::array<std::string_view, 2> kPlants = {"bm", "el"};
constexpr std::array<std::string_view, 2> kIntegrators = {"dopri", "rk4"};
constexpr std::array<std::string_view, 3> kModels = {"el", "exact-circuit", "paper-circuit"};
constexpr std::array<std::string_view, 2> kDrives = {"force", "speed"};
constexpr std::array<std::string_view, 6> kPresets = {"fig3",         "fig6", "fig7",
                                                      "fig7-literal", "fig8", "swingup"};

// a supervisor limit: absent means the simulator's automatic value; Degrees:
// the file's unit is deg, the stored one rad (a bool, not the scale itself:
// clang 14 takes no floating-point template arguments)
template <auto Member, auto Limit, bool Degrees>
ScenarioField SupervisorLimit(std::string_view key, std::string_view unit, std::string_view meaning,
                              std::string_view unset) {
  ScenarioField f = Number("supervisor", key, unit, meaning, 0.0, true, kInf);
  static constexpr double Scale = Degrees ? kRadPerDeg : 1.0;
  f.unset = unset;
  f.get = [](const Scenario& s) -> std::optional<V> {
    const std::optional<double>& v = s.config.supervisor.*Member;
    if (!v) return std::nullopt;
    return V(*v / Scale);
  };
  f.set = [](Scenario& s, const V& v) {
    s.config.supervisor.*Member = std::get<double>(v) * Scale;
  };
  f.effective = [](const Scenario& s) -> std::optional<V> {
    return V(EffectiveSupervisorLimits(s.config).*Limit / Scale);
  };
  f.converted = Degrees;
  return f;
}

swingup::SwingupSpec& Swing(Scenario& s) {
  if (!s.swingup) s.swingup.emplace();
  return *s.swingup;
}

// a [tuning] number: always present (TuningSettings' defaults)
template <auto Member>
ScenarioField TuningNumber(std::string_view key, std::string_view unit, std::string_view meaning,
                           double min, bool min_open, double max) {
  ScenarioField f = Number("tuning", key, unit, meaning, min, min_open, max);
  f.get = [](const Scenario& s) -> std::optional<V> { return V(s.config.tuning.*Member); };
  f.set = [](Scenario& s, const V& v) { s.config.tuning.*Member = std::get<double>(v); };
  return f;
}

ExcitationSpec& Excite(Scenario& s) {
  if (!s.excitation) s.excitation.emplace();
  return *s.excitation;
}

// an [excitation] number: absent without one, the spec's value with one
template <auto Member>
ScenarioField ExciteNumber(std::string_view key, std::string_view unit, std::string_view meaning,
                           double min, bool min_open, double max) {
  ScenarioField f = Number("excitation", key, unit, meaning, min, min_open, max);
  f.unset = "no excitation";
  f.get = [](const Scenario& s) -> std::optional<V> {
    if (!s.excitation) return std::nullopt;
    return V((*s.excitation).*Member);
  };
  f.set = [](Scenario& s, const V& v) { Excite(s).*Member = std::get<double>(v); };
  return f;
}

constexpr std::array<std::string_view, 3> kExcitations = {"chirp", "prbs", "multisine"};

// a [swingup] number: absent without a swing-up, the spec's value with one
template <auto Member>
ScenarioField SwingNumber(std::string_view key, std::string_view unit, std::string_view meaning,
                          double min, bool min_open, double max) {
  ScenarioField f = Number("swingup", key, unit, meaning, min, min_open, max);
  f.unset = "no swing-up";
  f.get = [](const Scenario& s) -> std::optional<V> {
    if (!s.swingup) return std::nullopt;
    return V((*s.swingup).*Member);
  };
  f.set = [](Scenario& s, const V& v) { Swing(s).*Member = std::get<double>(v); };
  return f;
}

constexpr std::array<std::string_view, 2> kEstimators = {"filters", "tracking-error"};
constexpr std::array<std::string_view, 1> kFrom = {"down"};
constexpr std::array<std::string_view, 1> kHorizons = {"remaining"};
constexpr std::array<std::string_view, 5> kEstimatorKinds = {"ekf", "filters", "filters-kalman",
                                                             "kalman", "tvkf"};

std::vector<ScenarioField> MakeSchema() {
  std::vector<ScenarioField> t;
  // the root table
  {
    ScenarioField f = Field("", "name", "", "free text naming the scenario", Kind::kText);
    f.get = [](const Scenario& s) -> std::optional<V> { return V(s.name); };
    f.set = [](Scenario& s, const V& v) { s.name = std::get<std::string>(v); };
    t.push_back(f);
  }
  {
    ScenarioField f =
        Field("", "preset", "",
              "a built-in experiment to start from; every key below overrides it (absent: fig6)",
              Kind::kChoice);
    f.choices = kPresets;
    f.unset = "fig6's values";
    f.get = [](const Scenario& s) -> std::optional<V> {
      if (s.preset.empty()) return std::nullopt;
      return V(s.preset);
    };
    t.push_back(f);  // read before the other keys (ParseScenario)
  }
  {
    ScenarioField f = Field("", "rig", "",
                            "a rig file (cpdip params), relative to this file; its [filters] and "
                            "[actuator] max_voltage become the controller's",
                            Kind::kText);
    f.unset = "the built-in rig";
    f.get = [](const Scenario& s) -> std::optional<V> {
      if (s.rig.empty()) return std::nullopt;
      return V(s.rig);
    };
    t.push_back(f);  // read before the other keys (ParseScenario)
  }
  {
    ScenarioField f = Number("", "duration", "s", "length of the run", 0.0, true, 1e6);
    f.get = [](const Scenario& s) -> std::optional<V> { return V(s.config.duration_s); };
    f.set = [](Scenario& s, const V& v) { s.config.duration_s = std::get<double>(v); };
    t.push_back(f);
  }
  {
    ScenarioField f =
        Field("", "seed", "", "the measurement noise's generator seed", Kind::kInteger);
    f.min = 0;
    f.max = 9007199254740992.0;  // 2^53: every whole number up to it is a double
    f.get = [](const Scenario& s) -> std::optional<V> {
      return V(static_cast<std::int64_t>(s.config.seed));
    };
    f.set = [](Scenario& s, const V& v) {
      s.config.seed = static_cast<std::uint64_t>(std::get<std::int64_t>(v));
    };
    t.push_back(f);
  }
  {
    ScenarioField f = Number(
        "", "period", "s", "the controller's sample period Ts (the paper's 1 ms)", 0.0, true, 1.0);
    f.get = [](const Scenario& s) -> std::optional<V> { return V(s.config.controller.period_s); };
    f.set = [](Scenario& s, const V& v) { s.config.controller.period_s = std::get<double>(v); };
    t.push_back(f);
  }
  {
    ScenarioField f =
        Field("", "substeps", "", "RK4 steps per period (integrator = \"rk4\")", Kind::kInteger);
    f.min = 1;
    f.max = 10000;
    f.get = [](const Scenario& s) -> std::optional<V> {
      return V(static_cast<std::int64_t>(s.config.substeps));
    };
    f.set = [](Scenario& s, const V& v) {
      s.config.substeps = static_cast<int>(std::get<std::int64_t>(v));
    };
    t.push_back(f);
  }
  {
    ScenarioField f =
        Field("", "plant", "", "the plant's equations: \"el\" Euler-Lagrange, \"bm\" Brayton-Moser",
              Kind::kChoice);
    f.choices = kPlants;
    f.get = [](const Scenario& s) -> std::optional<V> {
      return V(std::string(s.config.plant == PlantForm::kBraytonMoser ? "bm" : "el"));
    };
    f.set = [](Scenario& s, const V& v) {
      s.config.plant =
          std::get<std::string>(v) == "bm" ? PlantForm::kBraytonMoser : PlantForm::kEulerLagrange;
    };
    t.push_back(f);
  }
  {
    ScenarioField f = Field("", "integrator", "",
                            "\"rk4\": `substeps` fixed steps per period; \"dopri\": adaptive "
                            "Dormand-Prince to rtol 1e-10 (for accuracy checks)",
                            Kind::kChoice);
    f.choices = kIntegrators;
    f.get = [](const Scenario& s) -> std::optional<V> {
      return V(std::string(s.config.integrator == Integrator::kDormandPrince ? "dopri" : "rk4"));
    };
    f.set = [](Scenario& s, const V& v) {
      s.config.integrator =
          std::get<std::string>(v) == "dopri" ? Integrator::kDormandPrince : Integrator::kRk4;
    };
    t.push_back(f);
  }
  {
    ScenarioField f = Field("", "ideal", "",
                            "exact full-state feedback: no sensors, filters, limits or "
                            "disturbances, the command taken as the force in N",
                            Kind::kBoolean);
    f.get = [](const Scenario& s) -> std::optional<V> { return V(s.config.ideal); };
    f.set = [](Scenario& s, const V& v) { s.config.ideal = std::get<bool>(v); };
    t.push_back(f);
  }
  {
    ScenarioField f = Vector("", "initial_state", "m, rad, rad, m/s, rad/s, rad/s",
                             "x, th1, th2, xd, th1d, th2d at switch-on", 6, -kInf, kInf);
    f.allow_inf = false;
    f.get = [](const Scenario& s) -> std::optional<V> { return V(ToList(s.config.x0)); };
    f.set = [](Scenario& s, const V& v) {
      s.config.x0 = FromList(std::get<std::vector<double>>(v));
    };
    t.push_back(f);
  }
  {
    ScenarioField f = Vector("", "reference", "m, rad, rad, m/s, rad/s, rad/s",
                             "x_ref of u = -K (x - x_ref)", 6, -kInf, kInf);
    f.allow_inf = false;
    f.get = [](const Scenario& s) -> std::optional<V> {
      return V(ToList(s.config.controller.x_ref));
    };
    f.set = [](Scenario& s, const V& v) {
      s.config.controller.x_ref = FromList(std::get<std::vector<double>>(v));
    };
    t.push_back(f);
  }
  {
    ScenarioField f =
        Number("", "computation_delay", "s",
               "the command written at t_k takes effect at t_k + this (the DS1103's computing "
               "time); less than the period",
               0.0, false, 1.0);
    f.get = [](const Scenario& s) -> std::optional<V> { return V(s.config.computation_delay_s); };
    f.set = [](Scenario& s, const V& v) { s.config.computation_delay_s = std::get<double>(v); };
    t.push_back(f);
  }
  {
    ScenarioField f =
        Number("", "drive_delay", "s",
               "the drive's transport delay: the command takes effect this much later, a whole "
               "number of periods (0 V until the first arrives)",
               0.0, false, 0.1);
    f.get = [](const Scenario& s) -> std::optional<V> { return V(s.config.drive_delay_s); };
    f.set = [](Scenario& s, const V& v) { s.config.drive_delay_s = std::get<double>(v); };
    t.push_back(f);
  }
  {
    ScenarioField f = Field("", "assumptions", "",
                            "decisions the results depend on, printed with them; in place of "
                            "what the preset and the other keys imply",
                            Kind::kTextList);
    f.unset = "what the preset and the other keys imply";
    f.get = [](const Scenario& s) -> std::optional<V> {
      if (!s.own_assumptions) return std::nullopt;
      return V(s.assumptions);
    };
    f.set = [](Scenario& s, const V& v) {
      s.assumptions = std::get<std::vector<std::string>>(v);
      s.own_assumptions = true;
    };
    f.effective = [](const Scenario& s) -> std::optional<V> { return V(s.assumptions); };
    t.push_back(f);
  }

  // [controller]: the gain or its design, the filters, the limits
  {
    ScenarioField f = Vector("controller", "gain", "V per SI unit",
                             "K of u = -K (x - x_ref) on [x, th1, th2, xd, th1d, th2d]; or the "
                             "LQR design keys below, not both",
                             6, -kInf, kInf);
    f.allow_inf = false;
    f.unset = "designed from the keys below";
    f.effective = [](const Scenario& s) -> std::optional<V> {
      return V(ToList(s.config.controller.K.transpose()));
    };
    f.get = [](const Scenario& s) -> std::optional<V> {
      if (s.design) return std::nullopt;
      return V(ToList(s.config.controller.K.transpose()));
    };
    f.set = [](Scenario& s, const V& v) {
      s.config.controller.K = FromList(std::get<std::vector<double>>(v)).transpose();
    };
    t.push_back(f);
  }
  {
    ScenarioField f = Field("controller", "model", "",
                            "LQR design on this model's upright linearisation: \"el\" "
                            "(mechanical), \"paper-circuit\" (eqs 22-23), \"exact-circuit\"",
                            Kind::kChoice);
    f.choices = kModels;
    f.unset = "\"el\" (with a design)";
    f.get = [](const Scenario& s) -> std::optional<V> {
      if (!s.design) return std::nullopt;
      return V(s.design->model);
    };
    f.set = [](Scenario& s, const V& v) { Design(s).model = std::get<std::string>(v); };
    t.push_back(f);
  }
  {
    ScenarioField f = Field("controller", "actuator", "",
                            "design with the rig's drive folded into the model: \"force\" "
                            "(newton_per_volt) or \"speed\" (its speed loop; the input is the "
                            "speed command)",
                            Kind::kChoice);
    f.choices = kDrives;
    f.unset = "the model's input is the force, 1 V = 1 N";
    f.get = [](const Scenario& s) -> std::optional<V> {
      if (!s.design || s.design->actuator.empty()) return std::nullopt;
      return V(s.design->actuator);
    };
    f.set = [](Scenario& s, const V& v) { Design(s).actuator = std::get<std::string>(v); };
    t.push_back(f);
  }
  {
    ScenarioField f =
        Vector("controller", "q", "", "the diagonal of Q (Section 3's: 10, 100, 2500, 0, 0.1, 0.1)",
               6, 0.0, kInf);
    f.allow_inf = false;
    f.unset = "the paper's 10, 100, 2500, 0, 0.1, 0.1";
    f.get = [](const Scenario& s) -> std::optional<V> {
      if (!s.design || s.design->bryson) return std::nullopt;
      return V(ToList(s.design->q));
    };
    f.set = [](Scenario& s, const V& v) {
      Design(s).q = FromList(std::get<std::vector<double>>(v));
    };
    t.push_back(f);
  }
  {
    ScenarioField f = Number("controller", "r", "", "R (the paper's 0.01)", 0.0, true, 1e12);
    f.unset = "the paper's 0.01";
    f.get = [](const Scenario& s) -> std::optional<V> {
      if (!s.design || s.design->bryson) return std::nullopt;
      return V(s.design->r);
    };
    f.set = [](Scenario& s, const V& v) { Design(s).r = std::get<double>(v); };
    t.push_back(f);
  }
  {
    ScenarioField f = Vector("controller", "bryson", "SI units",
                             "Bryson's rule in place of q and r: the largest acceptable error of "
                             "each state (inf: no weight), Q = diag(1/e^2)",
                             6, -kInf, kInf);
    f.unset = "q and r";
    f.get = [](const Scenario& s) -> std::optional<V> {
      if (!s.design || !s.design->bryson) return std::nullopt;
      return V(*s.design->bryson);
    };
    f.set = [](Scenario& s, const V& v) { Design(s).bryson = std::get<std::vector<double>>(v); };
    t.push_back(f);
  }
  {
    ScenarioField f =
        Number("controller", "umax", "V", "Bryson's largest input, R = 1/umax^2", 0.0, true, 1e6);
    f.unset = "10 (with bryson)";
    f.get = [](const Scenario& s) -> std::optional<V> {
      if (!s.design || !s.design->bryson) return std::nullopt;
      return V(s.design->umax);
    };
    f.set = [](Scenario& s, const V& v) { Design(s).umax = std::get<double>(v); };
    t.push_back(f);
  }
  {
    ScenarioField f = Field("controller", "discrete", "",
                            "design by dlqr on the plant sampled with a zero-order hold at the "
                            "period",
                            Kind::kBoolean);
    f.unset = "false (with a design)";
    f.get = [](const Scenario& s) -> std::optional<V> {
      if (!s.design) return std::nullopt;
      return V(s.design->discrete);
    };
    f.set = [](Scenario& s, const V& v) { Design(s).discrete = std::get<bool>(v); };
    t.push_back(f);
  }
  {
    ScenarioField f =
        Number("controller", "cart_cutoff", "Hz", "eq 32 filter bandwidth for xd", 0.0, true, 1e5);
    f.unset = "the rig's";
    f.get = [](const Scenario& s) -> std::optional<V> {
      if (!s.config.controller.cart_cutoff_hz) return std::nullopt;
      return V(*s.config.controller.cart_cutoff_hz);
    };
    f.set = [](Scenario& s, const V& v) {
      s.config.controller.cart_cutoff_hz = std::get<double>(v);
    };
    f.effective = [](const Scenario& s) -> std::optional<V> {
      return V(EffectiveControllerParams(s.config).filters.cart_cutoff_hz);
    };
    t.push_back(f);
  }
  {
    ScenarioField f = Number("controller", "link_cutoff", "Hz",
                             "eq 32 filter bandwidth for th1d, th2d", 0.0, true, 1e5);
    f.unset = "the rig's";
    f.get = [](const Scenario& s) -> std::optional<V> {
      if (!s.config.controller.link_cutoff_hz) return std::nullopt;
      return V(*s.config.controller.link_cutoff_hz);
    };
    f.set = [](Scenario& s, const V& v) {
      s.config.controller.link_cutoff_hz = std::get<double>(v);
    };
    f.effective = [](const Scenario& s) -> std::optional<V> {
      return V(EffectiveControllerParams(s.config).filters.link_cutoff_hz);
    };
    t.push_back(f);
  }
  {
    ScenarioField f =
        Number("controller", "damping", "", "eq 32 damping ratio zeta", 0.0, true, 10.0);
    f.unset = "the rig's";
    f.get = [](const Scenario& s) -> std::optional<V> {
      if (!s.config.controller.damping) return std::nullopt;
      return V(*s.config.controller.damping);
    };
    f.set = [](Scenario& s, const V& v) { s.config.controller.damping = std::get<double>(v); };
    f.effective = [](const Scenario& s) -> std::optional<V> {
      return V(EffectiveControllerParams(s.config).filters.damping);
    };
    t.push_back(f);
  }
  {
    ScenarioField f =
        Number("controller", "max_voltage", "V", "the command's limit +-this", 0.0, true, 1e4);
    f.unset = "the rig's";
    f.get = [](const Scenario& s) -> std::optional<V> {
      if (!s.config.controller.max_voltage_v) return std::nullopt;
      return V(*s.config.controller.max_voltage_v);
    };
    f.set = [](Scenario& s, const V& v) {
      s.config.controller.max_voltage_v = std::get<double>(v);
    };
    f.effective = [](const Scenario& s) -> std::optional<V> {
      return V(EffectiveControllerParams(s.config).max_voltage_v);
    };
    t.push_back(f);
  }
  {
    ScenarioField f =
        Number("controller", "slew_limit", "V/s",
               "the command's largest change per second (inf: none)", 0.0, true, kInf);
    f.get = [](const Scenario& s) -> std::optional<V> {
      return V(s.config.controller.max_slew_v_per_s);
    };
    f.set = [](Scenario& s, const V& v) {
      s.config.controller.max_slew_v_per_s = std::get<double>(v);
    };
    t.push_back(f);
  }

  // [noise]
  {
    ScenarioField f = Vector("noise", "variance", "m^2, rad^2, rad^2",
                             "white noise added to the measured x, th1, th2 (Fig 7)", 3, 0.0, 1e6);
    f.allow_inf = false;
    f.get = [](const Scenario& s) -> std::optional<V> {
      return V(ToList(s.config.noise_variance));
    };
    f.set = [](Scenario& s, const V& v) {
      s.config.noise_variance = FromList(std::get<std::vector<double>>(v));
    };
    t.push_back(f);
  }
  {
    ScenarioField f =
        Number("noise", "command", "V",
               "white noise added to the command at the drive, its standard deviation (drawn "
               "from the run's seed, a stream apart from the measurement noise's)",
               0.0, false, 100.0);
    f.get = [](const Scenario& s) -> std::optional<V> { return V(s.config.command_noise_v); };
    f.set = [](Scenario& s, const V& v) { s.config.command_noise_v = std::get<double>(v); };
    t.push_back(f);
  }

  // [estimator]
  {
    ScenarioField f = Field("estimator", "kind", "",
                            "the controller's estimator: \"filters\" (eq 32's, the paper's), "
                            "\"kalman\" (the steady-state Kalman filter of the sampled upright "
                            "model), \"ekf\" (an extended Kalman filter on the nonlinear model) "
                            "or \"tvkf\" (the time-varying Kalman filter along a swing-up's plan, "
                            "then the upright model's); \"filters-kalman\": eq 32's filters on a "
                            "swing-up's tracking error, the upright Kalman filter from the catch",
                            Kind::kChoice);
    f.choices = kEstimatorKinds;
    f.get = [](const Scenario& s) -> std::optional<V> {
      return V(std::string(ToString(s.config.controller.estimator)));
    };
    f.set = [](Scenario& s, const V& v) {
      s.config.controller.estimator = *ParseEstimatorKind(std::get<std::string>(v));
    };
    t.push_back(f);
  }
  {
    ScenarioField f = Vector("estimator", "process_noise", "m^2, rad^2, rad^2, (m/s)^2, (rad/s)^2",
                             "the Kalman filters' W diagonal: the state's variance added per "
                             "period (x, th1, th2, xd, th1d, th2d)",
                             6, 0.0, 1e6);
    f.allow_inf = false;
    f.unset = "1 m/s^2 on the cart, 10 rad/s^2 on each joint held over a period";
    f.get = [](const Scenario& s) -> std::optional<V> {
      if (!s.config.controller.process_noise) return std::nullopt;
      return V(ToList(*s.config.controller.process_noise));
    };
    f.set = [](Scenario& s, const V& v) {
      s.config.controller.process_noise =
          Eigen::Matrix<double, 6, 1>(FromList(std::get<std::vector<double>>(v)));
    };
    f.effective = [](const Scenario& s) -> std::optional<V> {
      return V(ToList(DefaultProcessNoise(s.config.controller.period_s)));
    };
    t.push_back(f);
  }
  {
    ScenarioField f = Vector("estimator", "measurement_noise", "m^2, rad^2, rad^2",
                             "the Kalman filters' V diagonal: the variance of the measured x, "
                             "th1, th2",
                             3, 0.0, 1e6);
    f.allow_inf = false;
    f.min_open = true;
    f.unset = "[noise] variance plus each encoder's count^2 / 12";
    f.get = [](const Scenario& s) -> std::optional<V> {
      if (!s.config.controller.measurement_noise) return std::nullopt;
      return V(ToList(*s.config.controller.measurement_noise));
    };
    f.set = [](Scenario& s, const V& v) {
      s.config.controller.measurement_noise = FromList(std::get<std::vector<double>>(v));
    };
    f.effective = [](const Scenario& s) -> std::optional<V> {
      return V(ToList(DefaultMeasurementNoise(s.config.rig, s.config.noise_variance)));
    };
    t.push_back(f);
  }

  // [disturbance]: the test signal on the command and a force pulse on the cart
  const auto impulse = [&t](std::string_view key, std::string_view unit, std::string_view meaning,
                            double min, bool open, double max, auto get, auto set) {
    ScenarioField f = Number("disturbance", key, unit, meaning, min, open, max);
    f.get = get;
    f.set = set;
    t.push_back(f);
  };
  impulse(
      "impulse_amplitude", "V",
      "rectangular impulses added to the command before its limit (Fig 8; 0: none)", -1e4, false,
      1e4,
      [](const Scenario& s) -> std::optional<V> {
        return V(s.config.controller.test_signal.impulse_amplitude_v);
      },
      [](Scenario& s, const V& v) {
        s.config.controller.test_signal.impulse_amplitude_v = std::get<double>(v);
      });
  impulse(
      "impulse_period", "s", "the impulses' period", 0.0, true, 1e6,
      [](const Scenario& s) -> std::optional<V> {
        return V(s.config.controller.test_signal.impulse_period_s);
      },
      [](Scenario& s, const V& v) {
        s.config.controller.test_signal.impulse_period_s = std::get<double>(v);
      });
  impulse(
      "impulse_width", "s", "each impulse's width", 0.0, false, 1e6,
      [](const Scenario& s) -> std::optional<V> {
        return V(s.config.controller.test_signal.impulse_width_s);
      },
      [](Scenario& s, const V& v) {
        s.config.controller.test_signal.impulse_width_s = std::get<double>(v);
      });
  impulse(
      "impulse_start", "s", "when the first impulse begins", 0.0, false, 1e6,
      [](const Scenario& s) -> std::optional<V> {
        return V(s.config.controller.test_signal.impulse_start_s);
      },
      [](Scenario& s, const V& v) {
        s.config.controller.test_signal.impulse_start_s = std::get<double>(v);
      });
  impulse(
      "pulse_force", "N", "a force pulse on the cart (0: none)", -1e6, false, 1e6,
      [](const Scenario& s) -> std::optional<V> { return V(s.config.force_pulse.force_n); },
      [](Scenario& s, const V& v) { s.config.force_pulse.force_n = std::get<double>(v); });
  impulse(
      "pulse_start", "s", "when the pulse begins", 0.0, false, 1e6,
      [](const Scenario& s) -> std::optional<V> { return V(s.config.force_pulse.start_s); },
      [](Scenario& s, const V& v) { s.config.force_pulse.start_s = std::get<double>(v); });
  impulse(
      "pulse_duration", "s", "how long the pulse lasts", 0.0, false, 1e6,
      [](const Scenario& s) -> std::optional<V> { return V(s.config.force_pulse.duration_s); },
      [](Scenario& s, const V& v) { s.config.force_pulse.duration_s = std::get<double>(v); });

  // [limits]: the simulator's fall verdict, on the true state
  {
    ScenarioField f =
        Number("limits", "angle_deg", "deg",
               "fallen when |th1| or |th1 + th2| (true angles) passes this", 0.0, true, 180.0);
    f.get = [](const Scenario& s) -> std::optional<V> {
      return V(s.config.angle_limit_rad / kRadPerDeg);
    };
    f.set = [](Scenario& s, const V& v) {
      s.config.angle_limit_rad = std::get<double>(v) * kRadPerDeg;
    };
    f.converted = true;
    t.push_back(f);
  }
  {
    ScenarioField f =
        Number("limits", "rail", "m", "fallen off the rail when |x| passes this", 0.0, true, 1e3);
    f.unset = "the rig's rail.half_travel";
    f.get = [](const Scenario& s) -> std::optional<V> {
      if (!s.config.rail_limit_m) return std::nullopt;
      return V(*s.config.rail_limit_m);
    };
    f.set = [](Scenario& s, const V& v) { s.config.rail_limit_m = std::get<double>(v); };
    f.effective = [](const Scenario& s) -> std::optional<V> {
      return V(EffectiveRailLimit(s.config));
    };
    t.push_back(f);
  }

  // [supervisor]: the safety state machine's trips, on the estimate
  t.push_back(
      SupervisorLimit<&SupervisorConfig::cart_travel_m, &SupervisorLimits::cart_travel_m, false>(
          "cart_travel", "m", "trips when the estimated |x| passes this", "2 x limits.rail"));
  t.push_back(SupervisorLimit<&SupervisorConfig::angle_window_rad,
                              &SupervisorLimits::angle_window_rad, true>(
      "angle_window_deg", "deg", "trips when an estimated |th1| or |th1 + th2| passes this",
      "max(90, 2 x limits.angle_deg)"));
  t.push_back(SupervisorLimit<&SupervisorConfig::cart_rate_m_per_s,
                              &SupervisorLimits::cart_rate_m_per_s, false>(
      "cart_rate", "m/s", "trips when the estimated |xd| passes this", "inf (none)"));
  t.push_back(SupervisorLimit<&SupervisorConfig::link_rate_rad_per_s,
                              &SupervisorLimits::link_rate_rad_per_s, false>(
      "link_rate", "rad/s", "trips when an estimated |th1d| or |th2d| passes this", "inf (none)"));
  t.push_back(
      SupervisorLimit<&SupervisorConfig::stale_after_s, &SupervisorLimits::stale_after_s, false>(
          "stale_after", "s", "trips when a measurement is older than this",
          "10 periods (a simulated one is never late)"));

  // [swingup]: from hanging (swingup/setup.hpp's SwingupSpec)
  using swingup::SwingupSpec;
  {
    ScenarioField f = Field("swingup", "from", "",
                            "where the swing starts: \"down\" (hanging at rest); this key, or any "
                            "other of [swingup], makes the run a swing-up",
                            Kind::kChoice);
    f.choices = kFrom;
    f.unset = "no swing-up";
    f.get = [](const Scenario& s) -> std::optional<V> {
      if (!s.swingup) return std::nullopt;
      return V(std::string("down"));
    };
    f.set = [](Scenario& s, const V&) { Swing(s); };
    t.push_back(f);
  }
  t.push_back(SwingNumber<&SwingupSpec::duration_s>("duration", "s", "the plan's duration T", 0.0,
                                                    true, 600.0));
  {
    ScenarioField f =
        Field("swingup", "min_time", "",
              "plan the shortest T within the limits instead (0.5 to 10 s)", Kind::kBoolean);
    f.unset = "no swing-up";
    f.get = [](const Scenario& s) -> std::optional<V> {
      if (!s.swingup) return std::nullopt;
      return V(s.swingup->min_time);
    };
    f.set = [](Scenario& s, const V& v) { Swing(s).min_time = std::get<bool>(v); };
    t.push_back(f);
  }
  {
    ScenarioField f =
        Field("swingup", "intervals", "", "the collocation's intervals N", Kind::kInteger);
    f.min = 10;
    f.max = 5000;
    f.unset = "no swing-up";
    f.get = [](const Scenario& s) -> std::optional<V> {
      if (!s.swingup) return std::nullopt;
      return V(static_cast<std::int64_t>(s.swingup->intervals));
    };
    f.set = [](Scenario& s, const V& v) {
      Swing(s).intervals = static_cast<int>(std::get<std::int64_t>(v));
    };
    t.push_back(f);
  }
  t.push_back(SwingNumber<&SwingupSpec::max_link_rate_rad_s>(
      "max_link_rate", "rad/s", "the plan keeps |th1d|, |th2d| within this (inf: none)", 0.0, true,
      kInf));
  t.push_back(SwingNumber<&SwingupSpec::max_cart_speed_m_s>(
      "max_cart_speed", "m/s", "the plan keeps |xd| within this (inf: none)", 0.0, true, kInf));
  t.push_back(SwingNumber<&SwingupSpec::rail_margin_m>(
      "rail_margin", "m", "the plan keeps |x| this far inside the rig's rail.half_travel", 0.0,
      false, 100.0));
  t.push_back(SwingNumber<&SwingupSpec::voltage_headroom>(
      "voltage_headroom", "",
      "the plan's |u| within this fraction of the rig's max_voltage (the rest: the feedback's)",
      0.0, true, 1.0));
  {
    ScenarioField f =
        Vector("swingup", "q", "",
               "the tracking LQR's diagonal of Q (absent: the paper's, Section 3)", 6, 0.0, 1e12);
    f.unset = "the paper's Q";
    f.get = [](const Scenario& s) -> std::optional<V> {
      if (!s.swingup || !s.swingup->q) return std::nullopt;
      return V(ToList(*s.swingup->q));
    };
    f.set = [](Scenario& s, const V& v) {
      Swing(s).q = Vector6(FromList(std::get<std::vector<double>>(v)));
    };
    t.push_back(f);
  }
  {
    ScenarioField f = Number("swingup", "r", "",
                             "the tracking LQR's R, per V^2 (absent: 0.2 per (N/V)^2 of the "
                             "drive; the paper's 0.01 outruns eq 32's filters)",
                             0.0, true, 1e12);
    f.unset = "0.2 per (N/V)^2 of the rig's drive";
    f.get = [](const Scenario& s) -> std::optional<V> {
      if (!s.swingup || !s.swingup->r) return std::nullopt;
      return V(*s.swingup->r);
    };
    f.set = [](Scenario& s, const V& v) { Swing(s).r = std::get<double>(v); };
    t.push_back(f);
  }
  {
    ScenarioField f = Field("swingup", "estimator", "",
                            "the rates during the swing: \"tracking-error\" (eq 32's filters on "
                            "y - y_plan, plus the plan's rates) or \"filters\" (on the readings)",
                            Kind::kChoice);
    f.choices = kEstimators;
    f.unset = "no swing-up";
    f.get = [](const Scenario& s) -> std::optional<V> {
      if (!s.swingup) return std::nullopt;
      return V(std::string(s.swingup->filter_tracking_error ? "tracking-error" : "filters"));
    };
    f.set = [](Scenario& s, const V& v) {
      Swing(s).filter_tracking_error = std::get<std::string>(v) == "tracking-error";
    };
    t.push_back(f);
  }
  t.push_back(SwingNumber<&SwingupSpec::settle_s>(
      "settle", "s", "the run goes on this long after the plan's end", 0.0, false, 1e4));
  {
    ScenarioField f = Vector("swingup", "tracking_bound", "m, rad, rad, m/s, rad/s, rad/s",
                             "the supervisor trips when |estimate - plan| passes this during the "
                             "swing (inf: none)",
                             6, 0.0, kInf);
    f.unset = "no swing-up";
    f.get = [](const Scenario& s) -> std::optional<V> {
      if (!s.swingup) return std::nullopt;
      return V(ToList(s.swingup->tracking_bound));
    };
    f.set = [](Scenario& s, const V& v) {
      Swing(s).tracking_bound = State(FromList(std::get<std::vector<double>>(v)));
    };
    t.push_back(f);
  }
  t.push_back(SwingNumber<&SwingupSpec::replan_interval_s>(
      "replan_interval", "s",
      "plan again from the estimate this often while the swing runs, whole periods (0: never)", 0.0,
      false, 1e4));
  t.push_back(SwingNumber<&SwingupSpec::replan_latency_s>(
      "replan_latency", "s",
      "a replan takes effect this long after the estimate it starts from, whole periods, at "
      "most replan_interval",
      0.0, true, 1e4));
  {
    ScenarioField f = Field("swingup", "horizon", "",
                            "a replan's horizon: \"remaining\" (to the first plan's end), so "
                            "far the only policy",
                            Kind::kChoice);
    f.choices = kHorizons;
    f.unset = "no swing-up";
    f.get = [](const Scenario& s) -> std::optional<V> {
      if (!s.swingup) return std::nullopt;
      return V(std::string(swingup::ToString(s.swingup->horizon)));
    };
    f.set = [](Scenario& s, const V& v) {
      Swing(s).horizon = *swingup::ParseHorizon(std::get<std::string>(v));
    };
    t.push_back(f);
  }
  t.push_back(SwingNumber<&SwingupSpec::min_horizon_s>(
      "min_horizon", "s", "no replan once the plan in use has less than this left", 0.0, true,
      1e4));
  {
    ScenarioField f = Field("swingup", "early_catch", "",
                            "hand over to the stationary gain once the estimate is inside the "
                            "box it is checked to catch from, before the plan's end "
                            "(docs/swingup.md)",
                            Kind::kBoolean);
    f.unset = "no swing-up";
    f.get = [](const Scenario& s) -> std::optional<V> {
      if (!s.swingup) return std::nullopt;
      return V(s.swingup->early_catch);
    };
    f.set = [](Scenario& s, const V& v) { Swing(s).early_catch = std::get<bool>(v); };
    t.push_back(f);
  }

  // [tuning]: what a running loop's changes are checked against (loop/tuning.hpp)
  t.push_back(TuningNumber<&TuningSettings::min_gain_margin>(
      "min_gain_margin", "",
      "a change's floor of gain margin, a factor both ways (the loop's gain may rise by it and "
      "fall by its inverse; 1.5 = 3.5 dB)",
      1.0, false, 1e3));
  t.push_back(TuningNumber<&TuningSettings::min_phase_margin_deg>(
      "min_phase_margin_deg", "deg", "a change's floor of phase margin", 0.0, false, 89.0));
  t.push_back(TuningNumber<&TuningSettings::revert_within_s>(
      "revert_within", "s",
      "a trip this soon after a change undoes it: the next arm runs the last good set", 0.0, true,
      3600.0));
  t.push_back(TuningNumber<&TuningSettings::reference_speed_m_per_s>(
      "reference_speed", "m/s", "a new reference's cart position is reached along a ramp this fast",
      0.0, true, 10.0));
  t.push_back(TuningNumber<&TuningSettings::reference_rate_rad_per_s>(
      "reference_rate", "rad/s", "... and its angles this fast", 0.0, true, 10.0));
  t.push_back(TuningNumber<&TuningSettings::transfer_v_per_s>(
      "transfer_rate", "V/s",
      "the bumpless transfer: a changed law's offset from the old one's command fades this fast",
      0.0, true, 1e6));
  // [excitation]: an identification's test signal (control/excitation.hpp)
  {
    ScenarioField f = Field("excitation", "kind", "",
                            "\"chirp\" (exponential sweep), \"prbs\" (+-A held at a clock of "
                            "2.5 f1) or \"multisine\"; this key, or any other of [excitation], "
                            "adds it to the command while the loop balances",
                            Kind::kChoice);
    f.choices = kExcitations;
    f.unset = "no excitation";
    f.get = [](const Scenario& s) -> std::optional<V> {
      if (!s.excitation) return std::nullopt;
      return V(std::string(ToString(s.excitation->kind)));
    };
    f.set = [](Scenario& s, const V& v) {
      const std::string& k = std::get<std::string>(v);
      Excite(s).kind = k == "prbs"        ? ExcitationKind::kPrbs
                       : k == "multisine" ? ExcitationKind::kMultisine
                                          : ExcitationKind::kChirp;
    };
    t.push_back(f);
  }
  t.push_back(ExciteNumber<&ExcitationSpec::amplitude_v>(
      "amplitude_v", "V",
      "its largest |v|, added before the command's limit (`cpdip excite` picks one for a share of "
      "the rail)",
      0.0, false, 1e4));
  {
    ScenarioField f =
        Vector("excitation", "band_hz", "Hz",
               "[f0, f1]: the band it spans, 0 < f0 < f1 <= the Nyquist frequency", 2, 0.0, 1e6);
    f.unset = "no excitation";
    f.get = [](const Scenario& s) -> std::optional<V> {
      if (!s.excitation) return std::nullopt;
      return V(std::vector<double>{s.excitation->f0_hz, s.excitation->f1_hz});
    };
    f.set = [](Scenario& s, const V& v) {
      const std::vector<double>& b = std::get<std::vector<double>>(v);
      Excite(s).f0_hz = b[0];
      Excite(s).f1_hz = b[1];
    };
    t.push_back(f);
  }
  t.push_back(ExciteNumber<&ExcitationSpec::start_s>(
      "start_s", "s", "when it begins, from the run's start", 0.0, false, 1e6));
  t.push_back(ExciteNumber<&ExcitationSpec::duration_s>(
      "duration_s", "s", "how long it lasts (at least one cycle of f0)", 0.0, true, 1e6));
  {
    ScenarioField f = Field("excitation", "seed", "", "the PRBS's coin and the multisine's phases",
                            Kind::kInteger);
    f.min = 0;
    f.max = 9007199254740992.0;  // 2^53
    f.unset = "no excitation";
    f.get = [](const Scenario& s) -> std::optional<V> {
      if (!s.excitation) return std::nullopt;
      return V(static_cast<std::int64_t>(s.excitation->seed));
    };
    f.set = [](Scenario& s, const V& v) {
      Excite(s).seed = static_cast<std::uint64_t>(std::get<std::int64_t>(v));
    };
    t.push_back(f);
  }
  return t;
}

}  // namespace

namespace io_detail {

const std::vector<ScenarioField>& Schema() {
  static const std::vector<ScenarioField> schema = MakeSchema();
  return schema;
}
std::string KeyName(const ScenarioField& f) {
  return f.section.empty() ? std::string(f.key) : fmt::format("{}.{}", f.section, f.key);
}

const ScenarioField& SchemaField(std::string_view section, std::string_view key) {
  const std::vector<ScenarioField>& schema = Schema();
  const auto at = std::find_if(schema.begin(), schema.end(),
                               [&](const auto& f) { return f.section == section && f.key == key; });
  assert(at != schema.end());
  return *at;
}

}  // namespace io_detail

namespace {

using io_detail::Schema;

constexpr std::array<ScenarioSection, 10> kSections = {
    ScenarioSection{"", "the run as a whole"},
    ScenarioSection{"controller",
                    "the rig's computer: the gain (or its LQR design), eq 32's filters, the "
                    "command's limits"},
    ScenarioSection{"noise", "measurement noise (Fig 7)"},
    ScenarioSection{"estimator",
                    "the controller's estimator of the state (docs/estimation.md): eq 32's "
                    "filters, or a Kalman filter (its W and V)"},
    ScenarioSection{"disturbance",
                    "impulses added to the command (Fig 8) and a force pulse on the cart"},
    ScenarioSection{"limits", "the simulator's fall verdict, on the true state"},
    ScenarioSection{"supervisor",
                    "the safety supervisor's trips, on the estimate (absent keys: the "
                    "simulator's automatic limits, loose enough to trip no run before it falls)"},
    ScenarioSection{"swingup",
                    "a swing-up from hanging (docs/swingup.md): any key (from = \"down\" with "
                    "the defaults) plans for the rig, tracks the plan and catches with the gain "
                    "above; the run starts hanging and lasts the plan plus `settle` unless "
                    "initial_state or duration say otherwise"},
    ScenarioSection{"excitation",
                    "a test signal for identification (docs/identification.md), added to the "
                    "command while the loop balances, inside the supervisor's limits"},
    ScenarioSection{"tuning",
                    "tuning the running loop (docs/tuning.md): the floors a change must keep, "
                    "the time a trip undoes it within, the reference ramp and the bumpless "
                    "transfer"},
};

}  // namespace

std::span<const ScenarioSection> ScenarioSections() { return kSections; }
std::span<const ScenarioField> ScenarioSchema() { return Schema(); }

namespace io_detail {

void RefuseOtherKind(const toml::table& root, std::string_view source, FileKind reading) {
  // what marks each kind at a file's top: the names only its own schema has
  std::vector<std::string> rig_marks, scenario_marks;
  const auto scenario_has = [](std::string_view name) {
    return std::any_of(
               Schema().begin(), Schema().end(),
               [&](const ScenarioField& f) { return f.section.empty() && f.key == name; }) ||
           std::any_of(kSections.begin(), kSections.end(),
                       [&](const ScenarioSection& s) { return !s.name.empty() && s.name == name; });
  };
  const auto rig_has = [](std::string_view name) {
    for (const SectionSpec& s : RigSchema()) {
      if (!s.name.empty() && s.name == name) return true;
      if (s.name.empty()) {
        for (const FieldSpec& f : s.fields) {
          if (f.key == name) return true;
        }
      }
    }
    return false;
  };
  for (auto&& [key, node] : root) {
    const std::string k(key.str());
    const bool in_rig = rig_has(k), in_scenario = scenario_has(k);
    const std::string shown = node.is_table() ? "[" + k + "]" : k;
    if (in_rig && !in_scenario) rig_marks.push_back(shown);
    if (in_scenario && !in_rig) scenario_marks.push_back(shown);
  }
  const auto marks = [](std::vector<std::string> v) {
    std::sort(v.begin(), v.end());
    if (v.size() > 4) v.resize(4);
    return fmt::format("{}", fmt::join(v, ", "));
  };
  if (reading == FileKind::kScenario && !rig_marks.empty() && scenario_marks.empty()) {
    throw InputError(fmt::format(
        "{}: this looks like a rig file, not a scenario ({} at its top): give it as the rig "
        "(the program's --params {}; Python's params= or cpdip.Rig.load), and a scenario file "
        "or a preset as the scenario",
        source, marks(rig_marks), source));
  }
  if (reading == FileKind::kRig && !scenario_marks.empty() && rig_marks.empty()) {
    throw InputError(fmt::format(
        "{}: this looks like a scenario file, not a rig ({} at its top): give it as the "
        "scenario (the program's SCENARIO argument; Python's scenario= or "
        "cpdip.Scenario.load), and a rig file to --params (params=)",
        source, marks(scenario_marks)));
  }
}

}  // namespace io_detail

}  // namespace cpdip
