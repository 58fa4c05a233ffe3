#include "cpdip/io/scenario_file.hpp"

// GCC 12 misreads std::optional<std::variant<..., std::vector<...>>> returns
// as possibly uninitialised under -O2 -fsanitize (a false positive: GCC
// PR 107919); every such value here is constructed in place.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

#include <fmt/format.h>

#include <toml++/toml.h>
#include <algorithm>
#include <array>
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
namespace {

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

ControllerDesignSpec& Design(Scenario& s) {
  if (!s.design) {
    s.design.emplace();
    s.design->q = Eigen::Map<const Eigen::VectorXd>(paper::kQDiagonal.data(), 6);  // Section 3
    s.design->r = paper::kR;
  }
  return *s.design;
}

// builders for the table
ScenarioField Field(std::string_view section, std::string_view key, std::string_view unit,
                    std::string_view meaning, Kind kind) {
  ScenarioField f;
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

const std::vector<ScenarioField>& Schema() {
  static const std::vector<ScenarioField> schema = MakeSchema();
  return schema;
}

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

std::string KeyName(const ScenarioField& f) {
  return f.section.empty() ? std::string(f.key) : fmt::format("{}.{}", f.section, f.key);
}

// --------------------------------------------------------------------------
// reading

class ScenarioReader {
 public:
  ScenarioReader(const toml::table& root, std::string_view source) : root_(root), source_(source) {}

  std::string Where(const toml::node& n) const {
    return n.source().begin.line ? fmt::format("{}:{}", source_, n.source().begin.line)
                                 : std::string(source_);
  }
  void Add(const std::string& message) { errors_.push_back(message); }
  void Fail(const toml::node& n, const std::string& key, const std::string& what) {
    Add(fmt::format("{}: {} = {}: expected {}", Where(n), key, io_detail::NodeText(n), what));
  }
  bool ok() const { return errors_.empty(); }
  void Throw() const {
    if (errors_.empty()) return;
    std::vector<std::string> sorted = errors_;
    io_detail::SortByLine(sorted, source_);
    std::string m;
    for (const std::string& e : sorted) m += (m.empty() ? "" : "\n") + e;
    throw InputError(m);
  }

  const toml::node* Node(const ScenarioField& f) const {
    if (f.section.empty()) return root_.get(f.key);
    const toml::node* t = root_.get(f.section);
    return t && t->is_table() ? t->as_table()->get(f.key) : nullptr;
  }

  // unknown sections and keys, with hints; sections that are not tables
  void CheckKnown() {
    std::vector<std::string> root_known;
    for (const ScenarioField& f : Schema()) {
      if (f.section.empty()) root_known.emplace_back(f.key);
    }
    for (const ScenarioSection& s : kSections) {
      if (!s.name.empty()) root_known.push_back(fmt::format("[{}]", s.name));
    }
    for (auto&& [key, node] : root_) {
      const std::string k(key.str());
      const ScenarioSection* section = nullptr;
      for (const ScenarioSection& s : kSections) {
        if (!s.name.empty() && s.name == k) section = &s;
      }
      const bool root_key = std::any_of(Schema().begin(), Schema().end(), [&](const auto& f) {
        return f.section.empty() && f.key == k;
      });
      if (!section && !root_key) {
        Add(fmt::format("{}: unknown {} \"{}\": {}", Where(node),
                        node.is_table() ? "section" : "key", k,
                        io_detail::Hint(node.is_table() ? "[" + k + "]" : k, root_known)));
        continue;
      }
      if (!section) continue;
      if (!node.is_table()) {
        Add(fmt::format("{}: {} = {}: expected a table [{}]", Where(node), k,
                        io_detail::NodeText(node), k));
        continue;
      }
      std::vector<std::string> known;
      for (const ScenarioField& f : Schema()) {
        if (f.section == k) known.emplace_back(f.key);
      }
      for (auto&& [sub, subnode] : *node.as_table()) {
        if (std::find(known.begin(), known.end(), std::string(sub.str())) == known.end()) {
          Add(fmt::format("{}: unknown key \"{}.{}\": {}", Where(subnode), k, sub.str(),
                          io_detail::Hint(sub.str(), known)));
        }
      }
    }
  }

  // the node as the field's kind, checked against its range; nullopt (and an
  // error recorded) when it is not
  std::optional<V> Read(const ScenarioField& f, const toml::node& n) {
    const std::string key = KeyName(f);
    const auto number = [](const toml::node& e) -> std::optional<double> {
      if (const auto* d = e.as_floating_point()) return d->get();
      if (const auto* i = e.as_integer()) return static_cast<double>(i->get());
      return std::nullopt;
    };
    const auto in_range = [&f](double v) {
      if (std::isnan(v)) return false;
      if (std::isinf(v) && !f.allow_inf) return false;
      const bool below = f.min_open ? !(v > f.min) : !(v >= f.min);
      return !below && v <= f.max;
    };
    switch (f.kind) {
      case Kind::kNumber: {
        const std::optional<double> v = number(n);
        if (!v || !in_range(*v)) {
          Fail(n, key, DescribeScenarioRange(f));
          return std::nullopt;
        }
        return V(*v);
      }
      case Kind::kInteger: {
        const auto* i = n.as_integer();
        if (!i || !in_range(static_cast<double>(i->get()))) {
          Fail(n, key, DescribeScenarioRange(f));
          return std::nullopt;
        }
        return V(static_cast<std::int64_t>(i->get()));
      }
      case Kind::kBoolean:
        if (!n.as_boolean()) {
          Fail(n, key, "true or false");
          return std::nullopt;
        }
        return V(n.as_boolean()->get());
      case Kind::kChoice:
      case Kind::kText: {
        const auto* s = n.as_string();
        if (!s || (f.kind == Kind::kText && s->get().empty())) {
          Fail(n, key, DescribeScenarioRange(f));
          return std::nullopt;
        }
        if (f.kind == Kind::kChoice &&
            std::find(f.choices.begin(), f.choices.end(), s->get()) == f.choices.end()) {
          Fail(n, key, DescribeScenarioRange(f));
          return std::nullopt;
        }
        return V(std::string(s->get()));
      }
      case Kind::kTextList: {
        const auto* a = n.as_array();
        std::vector<std::string> items;
        if (a) {
          for (const toml::node& e : *a) {
            if (!e.as_string()) {
              a = nullptr;
              break;
            }
            items.push_back(e.as_string()->get());
          }
        }
        if (!a) {
          Fail(n, key, "an array of strings");
          return std::nullopt;
        }
        return V(items);
      }
      case Kind::kVector: {
        const auto* a = n.as_array();
        if (!a || static_cast<int>(a->size()) != f.size) {
          Fail(n, key, fmt::format("an array of {}", DescribeScenarioRange(f)));
          return std::nullopt;
        }
        std::vector<double> items;
        for (std::size_t i = 0; i < a->size(); ++i) {
          const std::optional<double> v = number(*a->get(i));
          if (!v) {
            Fail(n, key, fmt::format("an array of {} numbers (item {} is not one)", f.size, i + 1));
            return std::nullopt;
          }
          if (!in_range(*v)) {
            Fail(n, key, fmt::format("{} (item {} is not)", DescribeScenarioRange(f), i + 1));
            return std::nullopt;
          }
          items.push_back(*v);
        }
        return V(items);
      }
    }
    return std::nullopt;
  }

 private:
  const toml::table& root_;
  std::string_view source_;
  std::vector<std::string> errors_;
};

// --------------------------------------------------------------------------
// writing

// the value's text; a number in a derived unit (degrees) gets the fewest
// digits that give back the same stored value
std::string ValueText(const ScenarioField& f, const Scenario& s, const V& value) {
  switch (f.kind) {
    case Kind::kNumber: {
      const double v = std::get<double>(value);
      if (f.converted && f.set && std::isfinite(v)) {
        Scenario exact = s, copy = s;
        f.set(exact, V(v));
        for (int digits = 15; digits <= 17; ++digits) {
          const double shorter = std::strtod(fmt::format("{:.{}g}", v, digits).c_str(), nullptr);
          f.set(copy, V(shorter));
          if (f.get(copy) == f.get(exact)) return TomlFloat(shorter);
        }
      }
      return TomlFloat(v);
    }
    case Kind::kInteger:
      return fmt::format("{}", std::get<std::int64_t>(value));
    case Kind::kBoolean:
      return std::get<bool>(value) ? "true" : "false";
    case Kind::kChoice:
    case Kind::kText:
      return TomlString(std::get<std::string>(value));
    case Kind::kTextList: {
      const auto& items = std::get<std::vector<std::string>>(value);
      if (items.empty()) return "[]";
      std::string out = "[\n";
      for (const std::string& i : items) out += fmt::format("  {},\n", TomlString(i));
      return out + "]";
    }
    case Kind::kVector: {
      std::string out = "[";
      for (double v : std::get<std::vector<double>>(value)) {
        out += (out.size() > 1 ? ", " : "") + TomlFloat(v);
      }
      return out + "]";
    }
  }
  return "";
}

}  // namespace

std::span<const ScenarioSection> ScenarioSections() { return kSections; }
std::span<const ScenarioField> ScenarioSchema() { return Schema(); }

std::string DescribeScenarioRange(const ScenarioField& f) {
  const std::string unit = f.unit.empty() ? std::string() : fmt::format(" {}", f.unit);
  switch (f.kind) {
    case Kind::kNumber:
    case Kind::kInteger:
    case Kind::kVector: {
      std::string what = f.kind == Kind::kInteger ? "a whole number"
                         : f.allow_inf            ? "a number"
                                                  : "a finite number";
      if (f.min > -kInf) {
        what += fmt::format(" {} {}", f.min_open ? ">" : ">=", FormatNumber(f.min));
      }
      if (f.max < kInf) what += fmt::format(" and <= {}", FormatNumber(f.max));
      if (f.kind != Kind::kVector) what += unit;
      if (f.allow_inf && f.max == kInf) what += " (inf: none)";
      if (f.kind == Kind::kVector) return fmt::format("{} numbers, each {}", f.size, what);
      return what;
    }
    case Kind::kBoolean:
      return "true or false";
    case Kind::kChoice: {
      std::string s = "one of";
      for (std::size_t i = 0; i < f.choices.size(); ++i) {
        s += fmt::format("{} \"{}\"", i == 0 ? "" : ",", f.choices[i]);
      }
      return s;
    }
    case Kind::kText:
      return "a non-empty string";
    case Kind::kTextList:
      return "an array of strings";
  }
  return "";
}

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

Scenario ParseScenario(std::string_view text, std::string_view source,
                       const std::filesystem::path& base_dir) {
  const toml::table root = io_detail::ParseToml(text, source);
  ScenarioReader r(root, source);
  io_detail::RefuseOtherKind(root, source, io_detail::FileKind::kScenario);
  r.CheckKnown();
  const std::vector<ScenarioField>& schema = Schema();
  const auto field = [&](std::string_view section, std::string_view key) -> const ScenarioField& {
    return *std::find_if(schema.begin(), schema.end(),
                         [&](const auto& f) { return f.section == section && f.key == key; });
  };
  const auto node = [&](std::string_view section, std::string_view key) {
    return r.Node(field(section, key));
  };

  // the preset first, then the rig: the other keys override what they bring
  Scenario s = PresetScenario("fig6");
  s.preset.clear();
  if (const toml::node* n = node("", "preset")) {
    if (!n->as_string()) {
      r.Read(field("", "preset"), *n);  // records the error
    } else {
      try {
        s = PresetScenario(n->as_string()->get());  // refuses an unknown name, naming the presets
      } catch (const InputError& e) {
        r.Add(fmt::format("{}: {}", r.Where(*n), e.what()));
      }
    }
  }
  const SimulationConfig preset = s.config;
  s.name = std::string(source);
  if (const toml::node* n = node("", "rig")) {
    if (const std::optional<V> v = r.Read(field("", "rig"), *n)) {
      s.rig = std::get<std::string>(*v);
      const std::filesystem::path p = std::filesystem::path(s.rig).is_absolute()
                                          ? std::filesystem::path(s.rig)
                                          : base_dir / s.rig;
      try {
        s.config.rig = LoadRigFile(p);
        s.assumptions.push_back("rig: " + p.string());
      } catch (const InputError& e) {
        r.Add(fmt::format("{}: rig = \"{}\": {}", r.Where(*n), s.rig, e.what()));
      }
    }
  }

  // every other key, in the schema's order
  std::set<std::string> given;
  for (const ScenarioField& f : schema) {
    if (!f.set) continue;  // preset, rig: read above
    const toml::node* n = r.Node(f);
    if (!n) continue;
    if (const std::optional<V> v = r.Read(f, *n)) {
      f.set(s, *v);
      given.insert(KeyName(f));
    }
  }

  // the gain, or its design: any design key, or an empty [controller] (the
  // paper's Q and R on the mechanical model)
  const toml::node* controller = root.get("controller");
  const bool empty_controller =
      controller && controller->is_table() && controller->as_table()->empty();
  const bool has_gain = given.count("controller.gain") > 0;
  const bool has_design =
      empty_controller || std::any_of(given.begin(), given.end(), [](const std::string& k) {
        return k == "controller.model" || k == "controller.actuator" || k == "controller.q" ||
               k == "controller.r" || k == "controller.bryson" || k == "controller.umax" ||
               k == "controller.discrete";
      });
  if (has_design) Design(s);
  bool designed = false;
  if (has_gain && has_design) {
    r.Fail(*node("controller", "gain"), "controller.gain",
           "either a gain or an LQR design (model, q, r, discrete), not both");
  } else if (has_design) {
    ControllerDesignSpec& d = *s.design;
    const bool qr = given.count("controller.q") || given.count("controller.r");
    if (d.bryson && qr) {
      r.Fail(*node("controller", "bryson"), "controller.bryson",
             "Bryson's errors or q and r, not both");
    } else if (!d.bryson && given.count("controller.umax")) {
      r.Fail(*node("controller", "umax"), "controller.umax", "it only with controller.bryson");
    } else if (r.ok()) {
      Eigen::MatrixXd q = d.q.asDiagonal(), rr = Eigen::MatrixXd::Constant(1, 1, d.r);
      bool weights = true;
      if (d.bryson) {
        try {
          const BrysonWeights w = Bryson(*d.bryson, d.umax);
          q = w.Q;
          rr = w.R;
        } catch (const InputError& e) {
          r.Add(fmt::format("{}: controller.bryson: {}", r.Where(*node("controller", "bryson")),
                            e.what()));
          weights = false;
        }
      }
      if (weights) {
        try {
          s.config.controller.K =
              DesignGain(s.config.rig, d.model, q, rr, d.discrete, s.config.controller.period_s,
                         d.actuator.empty() ? std::nullopt
                                            : std::optional<ActuatorModel>(ParseActuatorModel(
                                                  d.actuator, "controller.actuator")));
          designed = true;
          // a running loop's Q and R are designed the same way (docs/tuning.md)
          TuningSettings& t = s.config.tuning;
          t.design_model = d.model;
          t.design_drive = d.actuator.empty() ? std::nullopt
                                              : std::optional<ActuatorModel>(ParseActuatorModel(
                                                    d.actuator, "controller.actuator"));
          if (q.rows() == 6) t.q = Eigen::Matrix<double, 6, 1>(q.diagonal());
          t.r = rr(0, 0);
        } catch (const InputError& e) {
          r.Add(fmt::format("{}: [controller]: {}", r.Where(*controller), e.what()));
        }
      }
    }
  }
  if (!has_design) s.design.reset();
  if (!s.own_assumptions) {
    RefreshAssumptions(s, preset, designed);
    RefreshDriveAssumption(s);
  }

  // a swing-up: any [swingup] key (their set makes the spec), or the
  // preset; the plan for the final rig and spec, the start hanging and the
  // duration T + settle unless the file gives them (the preset's own plan
  // stands when the file changes neither its rig nor its spec)
  const bool replan = node("", "rig") != nullptr ||
                      std::any_of(given.begin(), given.end(),
                                  [](const std::string& k) { return k.starts_with("swingup."); });
  if (s.swingup && r.ok() && (replan || !s.config.controller.tracking)) {
    try {
      swingup::SwingupBuild b = swingup::BuildSwingup(s.config.rig, *s.swingup);
      swingup::UseSwingup(s.config, *s.swingup, b);
      if (!given.count("initial_state")) s.config.x0 = b.plan.x.front();
      if (!given.count("duration")) s.config.duration_s = b.plan.duration_s + s.swingup->settle_s;
    } catch (const InputError& e) {
      const toml::node* sw = root.get("swingup");
      r.Add(fmt::format("{}: [swingup]: {}", sw ? r.Where(*sw) : std::string(source), e.what()));
    }
  }

  // an [excitation]: sampled at the run's period (its keys' errors on their lines)
  if (s.excitation && r.ok()) {
    try {
      s.config.controller.test_signal.excitation =
          MakeExcitation(*s.excitation, s.config.controller.period_s);
    } catch (const InputError& e) {
      const std::string what = e.what();
      const toml::node* at = nullptr;
      for (const std::string_view key : {"amplitude_v", "band_hz", "start_s", "duration_s"}) {
        if (what.starts_with(fmt::format("excitation.{} =", key))) at = node("excitation", key);
      }
      if (at == nullptr) at = root.get("excitation");
      r.Add(fmt::format("{}: {}", at ? r.Where(*at) : std::string(source), what));
    }
  }

  // what no single key can see: the configuration as a whole
  if (r.ok()) {
    try {
      ValidateSimulation(s.config);
    } catch (const InputError& e) {
      // the line of the key most likely at fault
      const std::string what = e.what();
      const toml::node* blame = nullptr;
      const auto about = [&what](const char* words) {
        return what.find(words) != std::string::npos;
      };
      if (about("cart filter")) blame = node("controller", "cart_cutoff");
      if (about("link filter")) blame = node("controller", "link_cutoff");
      if (about("damping")) blame = node("controller", "damping");
      if (about("computation delay")) blame = node("", "computation_delay");
      if (about("drive delay")) blame = node("", "drive_delay");
      if (about("command noise")) blame = node("noise", "command");
      if (about("replan_interval =")) blame = node("swingup", "replan_interval");
      if (about("replan_latency =")) blame = node("swingup", "replan_latency");
      if (!blame && about("duration")) blame = node("", "duration");
      if (!blame) blame = node("", "period");
      if (!blame) blame = node("", "duration");
      r.Add(fmt::format("{}: {}", blame ? r.Where(*blame) : std::string(source), what));
    }
  }
  r.Throw();
  return s;
}

Scenario LoadScenarioFile(const std::filesystem::path& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw InputError(fmt::format("{}: is a directory, not a scenario file", path.string()));
  }
  return ParseScenario(io_detail::ReadText(path, "scenario"), path.string(), path.parent_path());
}

std::string FormatScenario(const Scenario& s, bool commented) {
  std::string out;
  if (commented) {
    out +=
        "# cpdip scenario file: one simulated experiment (docs/scenario-files.md).\n"
        "# SI units unless a key's name says otherwise; every key is optional, an absent key\n"
        "# keeps the preset's value. State order [x, th1, th2, xd, th1d, th2d]; u = -K (x - "
        "x_ref).\n";
  }
  for (const ScenarioSection& section : kSections) {
    if (!section.name.empty()) {
      out += "\n";
      if (commented) out += CommentBlock(section.meaning);
      out += fmt::format("[{}]\n", section.name);
    }
    for (const ScenarioField& f : Schema()) {
      if (f.section != section.name) continue;
      const std::optional<V> value = f.get(s);
      if (commented) {
        std::string head = f.unit.empty() ? "" : fmt::format("[{}] ", f.unit);
        out += CommentBlock(fmt::format("{}{}; {}", head, f.meaning, DescribeScenarioRange(f)));
      }
      if (value) {
        out += fmt::format("{} = {}\n", f.key, ValueText(f, s, *value));
        continue;
      }
      if (!commented) continue;
      // absent: commented out, with the value it takes
      const std::optional<V> taken = f.effective ? f.effective(s) : std::nullopt;
      if (!taken) {
        out += fmt::format("# {} = ...  (absent: {})\n", f.key, f.unset);
        continue;
      }
      std::string text = ValueText(f, s, *taken);
      std::string lines;
      for (std::size_t start = 0; start < text.size();) {
        const std::size_t end = std::min(text.find('\n', start), text.size());
        lines += (lines.empty() ? "" : "\n# ") + text.substr(start, end - start);
        start = end + 1;
      }
      out += fmt::format("# {} = {}  (absent: {})\n", f.key, lines, f.unset);
    }
  }
  return out;
}

}  // namespace cpdip
