#include "cpdip/loop/tuning.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>

#include "cpdip/control/design.hpp"
#include "cpdip/control/kalman.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/paper/paper.hpp"

namespace cpdip {

std::string_view ToString(TuningSource s) {
  switch (s) {
    case TuningSource::kCommandLine:
      return "command line";
    case TuningSource::kPage:
      return "page";
    case TuningSource::kFoxglove:
      return "foxglove";
    case TuningSource::kPython:
      return "python";
    case TuningSource::kScenario:
      return "scenario";
  }
  return "?";
}

std::string_view ToString(TuningVerdict v) {
  switch (v) {
    case TuningVerdict::kAccepted:
      return "accepted";
    case TuningVerdict::kRefused:
      return "refused";
    case TuningVerdict::kApplied:
      return "applied";
    case TuningVerdict::kReverted:
      return "reverted";
  }
  return "?";
}

std::string_view ToString(TuningReason r) {
  switch (r) {
    case TuningReason::kNone:
      return "none";
    case TuningReason::kUnknownName:
      return "unknown parameter";
    case TuningReason::kMalformed:
      return "malformed value";
    case TuningReason::kNonFinite:
      return "not finite";
    case TuningReason::kOutOfRange:
      return "out of range";
    case TuningReason::kLoosened:
      return "a limit loosened";
    case TuningReason::kOffRail:
      return "off the rail";
    case TuningReason::kNotStationary:
      return "not an equilibrium";
    case TuningReason::kUnstable:
      return "unstable";
    case TuningReason::kGainMargin:
      return "gain margin below the floor";
    case TuningReason::kPhaseMargin:
      return "phase margin below the floor";
    case TuningReason::kNotTunable:
      return "not tunable in this run";
    case TuningReason::kNoToken:
      return "no token";
    case TuningReason::kWrongToken:
      return "wrong token";
    case TuningReason::kDesignFailed:
      return "design failed";
    case TuningReason::kWithAnother:
      return "refused with another parameter";
    case TuningReason::kTrip:
      return "tripped after the change";
    case TuningReason::kNoControl:
      return "this run offers no tuning";
  }
  return "?";
}

namespace {

enum Index : int {
  kK = 0,
  kXref = 1,
  kQ = 2,
  kR = 3,
  kTestEnabled = 4,
  kTestAmplitude = 5,
  kSlew = 6,
  kCartTravel = 7,
  kAngleWindow = 8,
  kCartRate = 9,
  kLinkRate = 10,
  kProcessNoise = 11,
  kMeasurementNoise = 12,
};

constexpr TunableParameter kParameters[kTunableCount] = {
    {"/cpdip/controller/K", "V per SI unit of [x, th1, th2, xd, th1d, th2d]", 6, false,
     "the gain of u = -K (xh - x_ref)", "finite, |K_i| <= 1e5; the loop it makes checked"},
    {"/cpdip/controller/x_ref", "m, rad, rad, m/s, rad/s, rad/s", 6, false,
     "the state held; reached along a ramp",
     "|x| within 80% of the cart's travel, |th1|, |th2| <= 0.1 rad, rates 0"},
    {"/cpdip/controller/Q", "per SI unit squared", 6, false,
     "the LQR state weights (diagonal): the gain designed on the run's rig and period",
     ">= 0, finite, not all 0; with R"},
    {"/cpdip/controller/R", "per V^2", 1, false, "the LQR command weight", "> 0, finite"},
    {"/cpdip/test_signal/enabled", "", 1, true, "Fig 8's impulses on or off", "true or false"},
    {"/cpdip/test_signal/amplitude_v", "V", 1, false, "the impulses' amplitude",
     "0 to the command's limit"},
    {"/cpdip/limits/slew_v_per_s", "V/s", 1, false, "the command's largest rate of change",
     "0 (none) or up to 1e6"},
    {"/cpdip/limits/cart_travel_m", "m", 1, false, "the supervisor's |x| limit (0: none)",
     "> 0; only tightened while running"},
    {"/cpdip/limits/angle_window_rad", "rad", 1, false,
     "the supervisor's |th1|, |th1 + th2| window (0: none)", "> 0; only tightened while running"},
    {"/cpdip/limits/cart_rate_m_per_s", "m/s", 1, false, "the supervisor's |xd| limit (0: none)",
     "> 0; only tightened while running"},
    {"/cpdip/limits/link_rate_rad_per_s", "rad/s", 1, false,
     "the supervisor's |th1d|, |th2d| limit (0: none)", "> 0; only tightened while running"},
    {"/cpdip/estimator/process_noise", "variances per period (m^2, rad^2, (m/s)^2, ...)", 6, false,
     "the Kalman filter's W diagonal (estimator = kalman): the filter redesigned", ">= 0, finite"},
    {"/cpdip/estimator/measurement_noise", "m^2, rad^2, rad^2", 3, false,
     "the Kalman filter's V diagonal (estimator = kalman)", "> 0, finite"},
};

constexpr double kInf = std::numeric_limits<double>::infinity();

// a limit's numbers: +inf (none) as 0
double LimitNumber(double v) { return std::isfinite(v) ? v : 0.0; }

double* LimitField(SupervisorLimits& l, int index) {
  switch (index) {
    case kCartTravel:
      return &l.cart_travel_m;
    case kAngleWindow:
      return &l.angle_window_rad;
    case kCartRate:
      return &l.cart_rate_m_per_s;
    default:
      return &l.link_rate_rad_per_s;
  }
}

std::string Figure(double v) { return fmt::format("{:.4g}", v); }

}  // namespace

std::span<const TunableParameter> TunableParameters() { return kParameters; }

int FindTunableParameter(std::string_view name) {
  for (int i = 0; i < kTunableCount; ++i) {
    if (kParameters[i].name == name) return i;
  }
  return -1;
}

void TuningSettings::Validate() const {
  const auto positive = [](std::string_view key, double v) {
    if (!(v > 0.0) || !std::isfinite(v)) {
      throw InputError(fmt::format("[tuning] {} = {}: expected a finite value > 0", key, v));
    }
  };
  if (!(min_gain_margin >= 1.0) || !std::isfinite(min_gain_margin)) {
    throw InputError(
        fmt::format("[tuning] min_gain_margin = {}: expected a finite factor >= 1 (1: no floor)",
                    min_gain_margin));
  }
  if (!(min_phase_margin_deg >= 0.0) || !(min_phase_margin_deg < 90.0)) {
    throw InputError(fmt::format("[tuning] min_phase_margin_deg = {}: expected 0 to 90 deg",
                                 min_phase_margin_deg));
  }
  positive("revert_within_s", revert_within_s);
  positive("reference_speed_m_per_s", reference_speed_m_per_s);
  positive("reference_rate_rad_per_s", reference_rate_rad_per_s);
  positive("transfer_v_per_s", transfer_v_per_s);
}

void TunedSet::Numbers(int index, double* out) const noexcept {
  switch (index) {
    case kK:
      for (int i = 0; i < 6; ++i) out[i] = K[i];
      return;
    case kXref:
      for (int i = 0; i < 6; ++i) out[i] = x_ref[i];
      return;
    case kQ:
      for (int i = 0; i < 6; ++i) out[i] = Q_diag[i];
      return;
    case kR:
      out[0] = R;
      return;
    case kTestEnabled:
      out[0] = test_signal_enabled ? 1.0 : 0.0;
      return;
    case kTestAmplitude:
      out[0] = test_amplitude_v;
      return;
    case kSlew:
      out[0] = LimitNumber(slew_v_per_s);
      return;
    case kCartTravel:
      out[0] = LimitNumber(limits.cart_travel_m);
      return;
    case kAngleWindow:
      out[0] = LimitNumber(limits.angle_window_rad);
      return;
    case kCartRate:
      out[0] = LimitNumber(limits.cart_rate_m_per_s);
      return;
    case kLinkRate:
      out[0] = LimitNumber(limits.link_rate_rad_per_s);
      return;
    case kProcessNoise:
      for (int i = 0; i < 6; ++i) out[i] = process_noise[i];
      return;
    case kMeasurementNoise:
      for (int i = 0; i < 3; ++i) out[i] = measurement_noise[i];
      return;
    default:
      return;
  }
}

LawTuning TunedSet::Law(double transfer_step_v) const noexcept {
  LawTuning t;
  t.K = K;
  t.x_ref = x_ref;
  t.test_amplitude_v = test_signal_enabled ? test_amplitude_v : 0.0;
  t.slew_v_per_s = slew_v_per_s;
  t.kalman = has_kalman ? &kalman : nullptr;
  t.transfer_step_v = transfer_step_v;
  return t;
}

ParameterAssignment ParseAssignment(std::string_view text) {
  const std::size_t eq = text.find('=');
  if (eq == std::string_view::npos || eq == 0) {
    throw InputError(
        fmt::format("'{}': expected NAME=VALUE (a parameter of cpdip param list)", text));
  }
  ParameterAssignment a;
  a.name = std::string(text.substr(0, eq));
  if (!a.name.starts_with("/")) a.name = "/cpdip/" + a.name;
  std::string v(text.substr(eq + 1));
  v.erase(0, v.find_first_not_of(" \t"));
  v.erase(v.find_last_not_of(" \t") + 1);
  if (v == "true" || v == "false") {
    a.boolean = true;
    a.numbers = {v == "true" ? 1.0 : 0.0};
    return a;
  }
  if (v.size() >= 2 && v.front() == '[' && v.back() == ']') v = v.substr(1, v.size() - 2);
  std::size_t start = 0;
  while (start <= v.size()) {
    const std::size_t end = std::min(v.find(',', start), v.size());
    std::string item = v.substr(start, end - start);
    item.erase(0, item.find_first_not_of(" \t"));
    item.erase(item.find_last_not_of(" \t") + 1);
    std::size_t used = 0;
    double x = 0.0;
    bool ok = !item.empty();
    if (ok) {
      try {
        x = std::stod(item, &used);
      } catch (const std::exception&) {
        ok = false;
      }
    }
    if (!ok || used != item.size()) {
      throw InputError(
          fmt::format("{}: '{}' is not a number (expected a number, true, false, or "
                      "numbers separated by commas)",
                      a.name, item));
    }
    a.numbers.push_back(x);
    start = end + 1;
  }
  return a;
}

TuningModel::TuningModel(const Rig& rig, const ControllerParams& controller,
                         const SupervisorLimits& limits, double rail_m, double drive_lag_s,
                         int drive_delay_periods, const TuningSettings& settings)
    : rig_(rig), controller_(controller), rail_m_(rail_m), settings_(settings) {
  settings_.Validate();
  (void)MakeDesignModel(rig, settings_.design_model, "[tuning] design model");
  const DesignModel m = WithDrive(MakeDesignModel(rig, "el"), rig.actuator, rig.actuator.model);
  plant_ = SampledPlantWithDrive(m.A, m.B, drive_lag_s, drive_delay_periods, controller.period_s);
  tunable_ = controller.tracking == nullptr;
  TunedSet& s = initial_;
  s.K = controller.K;
  s.x_ref = controller.x_ref;
  s.test_signal_enabled = controller.test_signal.impulse_amplitude_v != 0.0;
  s.test_amplitude_v =
      s.test_signal_enabled ? controller.test_signal.impulse_amplitude_v : paper::kFig8ImpulseV;
  s.slew_v_per_s = controller.max_slew_v_per_s;
  s.limits = limits;
  if (settings_.q) s.Q_diag = *settings_.q;
  if (settings_.r) s.R = *settings_.r;
  if (controller.estimator == EstimatorKind::kKalman && controller.estimator_model) {
    s.process_noise = controller.estimator_model->W.diagonal();
    s.measurement_noise = controller.estimator_model->V.diagonal();
    s.kalman = KalmanConstants::Of(*controller.estimator_model, s.K, s.x_ref);
    s.has_kalman = true;
  }
}

SampledLoopAnalysis TuningModel::Analyse(const TunedSet& set) const {
  const ControllerParams& c = controller_;
  if (c.full_state) return AnalyseSampledLoop(plant_, FullStateAsLinear(), set.K, c.period_s, true);
  switch (c.estimator) {
    case EstimatorKind::kKalman:
    case EstimatorKind::kExtendedKalman: {
      // (an EKF analysed as the steady-state filter of its model about upright)
      EstimatorModel e = *c.estimator_model;
      if (set.has_kalman) {
        e.L = Eigen::Map<const Eigen::Matrix<double, 6, 3>>(set.kalman.l);
      }
      return AnalyseSampledLoop(plant_, KalmanAsLinear(e), set.K, c.period_s);
    }
    default:
      return AnalyseSampledLoop(plant_, FiltersAsLinear(c.filters, c.period_s), set.K, c.period_s);
  }
}

TuningOutcome TuningModel::Check(const TunedSet& in_force,
                                 std::span<const ParameterAssignment> changes) const {
  TuningOutcome o;
  o.set = in_force;
  o.set.changed = 0;
  const auto refuse = [&o, &in_force](int index, const std::string& name, TuningReason r,
                                      std::string why, double value = 0.0, double limit = 0.0) {
    o.accepted = false;
    o.set = in_force;  // (nothing of a refused set is kept)
    o.parameter = index;
    o.name = name;
    o.reason = r;
    o.value = value;
    o.limit = limit;
    o.message = fmt::format("{}: {}", name, why);
    return o;
  };
  if (changes.empty()) {
    return refuse(-1, "(none)", TuningReason::kMalformed, "an empty set: name one parameter");
  }
  if (!tunable_) {
    return refuse(FindTunableParameter(changes[0].name), changes[0].name, TuningReason::kNotTunable,
                  "a swing-up's run is not tuned while it runs (its schedule's gains are planned)");
  }
  bool gain = false, weights = false, noise = false;
  for (const ParameterAssignment& a : changes) {
    const int i = FindTunableParameter(a.name);
    if (i < 0) {
      return refuse(-1, a.name, TuningReason::kUnknownName,
                    "no such parameter (cpdip param list names them)");
    }
    const TunableParameter& p = kParameters[i];
    if (a.boolean != p.boolean || static_cast<int>(a.numbers.size()) != p.size) {
      return refuse(
          i, a.name, TuningReason::kMalformed,
          p.boolean ? "expected true or false"
                    : fmt::format("expected {} number{}, got {}{}", p.size, p.size == 1 ? "" : "s",
                                  a.numbers.size(), a.boolean ? " (a boolean)" : ""));
    }
    for (double v : a.numbers) {
      if (!std::isfinite(v)) {
        return refuse(i, a.name, TuningReason::kNonFinite, fmt::format("{} is not finite", v), v);
      }
    }
    if (o.set.changed & (1u << i)) {
      return refuse(i, a.name, TuningReason::kMalformed, "named twice in one set");
    }
    o.set.changed |= 1u << i;
    const std::vector<double>& n = a.numbers;
    switch (i) {
      case kK:
        for (double v : n) {
          if (std::abs(v) > 1e5) {
            return refuse(i, a.name, TuningReason::kOutOfRange,
                          fmt::format("|{}| is over 1e5", Figure(v)), std::abs(v), 1e5);
          }
        }
        for (int j = 0; j < 6; ++j) o.set.K[j] = n[static_cast<std::size_t>(j)];
        gain = true;
        break;
      case kXref: {
        const double travel = std::min(rail_m_, in_force.limits.cart_travel_m);
        if (std::abs(n[0]) > 0.8 * travel) {
          return refuse(i, a.name, TuningReason::kOffRail,
                        fmt::format("x = {} m is beyond 80% of the cart's travel (+-{} m)",
                                    Figure(n[0]), Figure(travel)),
                        std::abs(n[0]), 0.8 * travel);
        }
        for (int j = 1; j < 3; ++j) {
          if (std::abs(n[static_cast<std::size_t>(j)]) > 0.1) {
            return refuse(i, a.name, TuningReason::kOutOfRange,
                          fmt::format("an angle of {} rad: at most 0.1 rad from upright",
                                      Figure(n[static_cast<std::size_t>(j)])),
                          std::abs(n[static_cast<std::size_t>(j)]), 0.1);
          }
        }
        for (int j = 3; j < 6; ++j) {
          if (n[static_cast<std::size_t>(j)] != 0.0) {
            return refuse(i, a.name, TuningReason::kNotStationary,
                          "the rates must be 0 (a reference the rig can rest at)",
                          n[static_cast<std::size_t>(j)], 0.0);
          }
        }
        for (int j = 0; j < 6; ++j) o.set.x_ref[j] = n[static_cast<std::size_t>(j)];
        break;
      }
      case kQ: {
        bool any = false;
        for (double v : n) {
          if (v < 0.0) {
            return refuse(i, a.name, TuningReason::kOutOfRange,
                          fmt::format("a weight of {}: expected >= 0", Figure(v)), v, 0.0);
          }
          any = any || v > 0.0;
        }
        if (!any) {
          return refuse(i, a.name, TuningReason::kOutOfRange, "all weights 0: nothing to design");
        }
        for (int j = 0; j < 6; ++j) o.set.Q_diag[j] = n[static_cast<std::size_t>(j)];
        weights = true;
        break;
      }
      case kR:
        if (!(n[0] > 0.0)) {
          return refuse(i, a.name, TuningReason::kOutOfRange,
                        fmt::format("{}: expected > 0", Figure(n[0])), n[0], 0.0);
        }
        o.set.R = n[0];
        weights = true;
        break;
      case kTestEnabled:
        o.set.test_signal_enabled = n[0] != 0.0;
        break;
      case kTestAmplitude:
        if (!(n[0] >= 0.0) || n[0] > controller_.max_voltage_v) {
          return refuse(i, a.name, TuningReason::kOutOfRange,
                        fmt::format("{} V: expected 0 to the command's limit, {} V", Figure(n[0]),
                                    Figure(controller_.max_voltage_v)),
                        n[0], controller_.max_voltage_v);
        }
        o.set.test_amplitude_v = n[0];
        break;
      case kSlew:
        if (!(n[0] >= 0.0) || n[0] > 1e6) {
          return refuse(i, a.name, TuningReason::kOutOfRange,
                        fmt::format("{} V/s: expected 0 (none) to 1e6", Figure(n[0])), n[0], 1e6);
        }
        o.set.slew_v_per_s = n[0] == 0.0 ? kInf : n[0];
        break;
      case kCartTravel:
      case kAngleWindow:
      case kCartRate:
      case kLinkRate: {
        const double now = *LimitField(o.set.limits, i);
        const double next = n[0] == 0.0 ? kInf : n[0];
        if (n[0] < 0.0) {
          return refuse(i, a.name, TuningReason::kOutOfRange,
                        fmt::format("{}: expected > 0 (0: none)", Figure(n[0])), n[0], 0.0);
        }
        if (next > now) {
          return refuse(i, a.name, TuningReason::kLoosened,
                        fmt::format("{} would loosen the limit in force, {} (only tightened while "
                                    "running)",
                                    std::isfinite(next) ? Figure(next) : "none",
                                    std::isfinite(now) ? Figure(now) : "none"),
                        LimitNumber(next), LimitNumber(now));
        }
        *LimitField(o.set.limits, i) = next;
        break;
      }
      case kProcessNoise:
      case kMeasurementNoise: {
        if (controller_.estimator != EstimatorKind::kKalman) {
          return refuse(i, a.name, TuningReason::kNotTunable,
                        fmt::format("the run's estimator is {}, not kalman",
                                    ToString(controller_.estimator)));
        }
        for (double v : n) {
          if (i == kProcessNoise ? v < 0.0 : !(v > 0.0)) {
            return refuse(i, a.name, TuningReason::kOutOfRange,
                          fmt::format("a variance of {}: expected {}", Figure(v),
                                      i == kProcessNoise ? ">= 0" : "> 0"),
                          v, 0.0);
          }
        }
        if (i == kProcessNoise) {
          for (int j = 0; j < 6; ++j) o.set.process_noise[j] = n[static_cast<std::size_t>(j)];
        } else {
          for (int j = 0; j < 3; ++j) o.set.measurement_noise[j] = n[static_cast<std::size_t>(j)];
        }
        noise = true;
        break;
      }
      default:
        break;
    }
  }
  if (gain && weights) {
    return refuse(kK, "/cpdip/controller/K", TuningReason::kMalformed,
                  "a gain and the weights Q, R in one set: give one or the other");
  }
  const auto t0 = std::chrono::steady_clock::now();
  if (weights) {
    if (!std::isfinite(o.set.R) || !o.set.Q_diag.allFinite()) {
      return refuse(std::isfinite(o.set.R) ? kQ : kR,
                    std::isfinite(o.set.R) ? "/cpdip/controller/Q" : "/cpdip/controller/R",
                    TuningReason::kMalformed,
                    "the run's gain was not designed from weights: give Q and R together");
    }
    try {
      const Eigen::MatrixXd Q = o.set.Q_diag.asDiagonal().toDenseMatrix();
      const Eigen::MatrixXd R = Eigen::MatrixXd::Constant(1, 1, o.set.R);
      o.set.K = DesignGain(rig_, settings_.design_model, Q, R, true, controller_.period_s,
                           settings_.design_drive);
    } catch (const std::exception& e) {
      return refuse(kQ, "/cpdip/controller/Q", TuningReason::kDesignFailed,
                    fmt::format("the discrete LQR on the run's rig gave no gain ({})", e.what()));
    }
    gain = true;
  } else if (gain) {
    o.set.Q_diag.setConstant(std::numeric_limits<double>::quiet_NaN());
    o.set.R = std::numeric_limits<double>::quiet_NaN();
  }
  if (noise) {
    try {
      const EstimatorModel e =
          DesignEstimatorModel(rig_, controller_.period_s, EstimatorKind::kKalman,
                               o.set.process_noise, o.set.measurement_noise);
      o.set.kalman = KalmanConstants::Of(e, o.set.K, o.set.x_ref);
      o.set.has_kalman = true;
    } catch (const std::exception& e) {
      return refuse(kProcessNoise, "/cpdip/estimator/process_noise", TuningReason::kDesignFailed,
                    fmt::format("the Kalman filter could not be designed ({})", e.what()));
    }
  }
  o.design_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  if (gain || noise) {
    const int blamed = noise && !gain ? kProcessNoise : (weights ? kQ : kK);
    const std::string name(kParameters[blamed].name);
    SampledLoopAnalysis loop = Analyse(o.set);
    const Margins& m = loop.margins;
    const double floor = settings_.min_gain_margin;
    if (!(loop.spectral_radius < 1.0)) {
      o.loop = std::move(loop);
      return refuse(blamed, name, TuningReason::kUnstable,
                    fmt::format("the sampled closed loop on the run's rig is unstable (largest "
                                "|z| = {:.6f})",
                                o.loop->spectral_radius),
                    o.loop->spectral_radius, 1.0);
    }
    if (m.gain_upper && *m.gain_upper < floor) {
      const double v = *m.gain_upper;
      o.loop = std::move(loop);
      return refuse(blamed, name, TuningReason::kGainMargin,
                    fmt::format("the upper gain margin {:.3f} is below the floor {:.3f}", v, floor),
                    v, floor);
    }
    if (m.gain_lower && *m.gain_lower > 1.0 / floor) {
      const double v = *m.gain_lower;
      o.loop = std::move(loop);
      return refuse(blamed, name, TuningReason::kGainMargin,
                    fmt::format("the lower gain margin {:.3f} is above {:.3f} (the floor {:.3f} "
                                "the other way)",
                                v, 1.0 / floor, floor),
                    v, 1.0 / floor);
    }
    if (m.phase_deg && *m.phase_deg < settings_.min_phase_margin_deg) {
      const double v = *m.phase_deg;
      o.loop = std::move(loop);
      return refuse(blamed, name, TuningReason::kPhaseMargin,
                    fmt::format("the phase margin {:.1f} deg is below the floor {:.1f} deg", v,
                                settings_.min_phase_margin_deg),
                    v, settings_.min_phase_margin_deg);
    }
    o.loop = std::move(loop);
  }
  o.accepted = true;
  o.reason = TuningReason::kNone;
  return o;
}

void TuningInbox::Publish(const TunedSet& s) noexcept {
  slots_[back_] = s;
  back_ = middle_.exchange(back_ | kFresh, std::memory_order_acq_rel) & kIndex;
}

const TunedSet* TuningInbox::Take() noexcept {
  if ((middle_.load(std::memory_order_acquire) & kFresh) == 0) return nullptr;
  front_ = middle_.exchange(front_, std::memory_order_acq_rel) & kIndex;
  return &slots_[front_];
}

LoopTuning::LoopTuning(const TunedSet& initial, const TuningSettings& settings,
                       double period_s) noexcept
    : in_force_(initial),
      good_(initial),
      period_s_(period_s),
      transfer_step_v_(settings.transfer_v_per_s * period_s),
      speed_m_per_s_(settings.reference_speed_m_per_s),
      rate_rad_per_s_(settings.reference_rate_rad_per_s),
      settle_periods_(static_cast<std::int64_t>(std::ceil(settings.revert_within_s / period_s))) {}

void LoopTuning::Apply(const TunedSet& next, std::int64_t k, Controller& controller,
                       Supervisor& supervisor) noexcept {
  // the reference in effect now (a ramp may be under way)
  const State from = ramping_
                         ? ramp_from_ + (ramp_to_ - ramp_from_) *
                                            std::min(1.0, static_cast<double>(k - ramp_start_) /
                                                              static_cast<double>(ramp_periods_))
                         : in_force_.x_ref;
  in_force_ = next;
  changed_at_ = k;
  settled_ = false;
  LawTuning t = next.Law(transfer_step_v_);
  t.x_ref = from;
  controller.Retune(t);
  supervisor.SetLimits(next.limits);
  const State d = next.x_ref - from;
  const double along = std::max(std::abs(d[0]) / speed_m_per_s_,
                                std::max(std::abs(d[1]), std::abs(d[2])) / rate_rad_per_s_);
  ramping_ = (d.array() != 0.0).any();
  if (ramping_) {
    ramp_from_ = from;
    ramp_to_ = next.x_ref;
    ramp_start_ = k;
    ramp_periods_ =
        std::max<std::int64_t>(1, static_cast<std::int64_t>(std::ceil(along / period_s_)));
    Ramp(k, controller);
  }
  Schedule();
}

void LoopTuning::Schedule() noexcept {
  next_due_ = ramping_   ? ramp_start_  // (every period of the ramp: k >= its start)
              : settled_ ? std::numeric_limits<std::int64_t>::max()
                         : changed_at_ + settle_periods_;
}

void LoopTuning::Due(std::int64_t k, Controller& controller) noexcept {
  if (ramping_) Ramp(k, controller);
  if (!settled_ && k - changed_at_ >= settle_periods_) {
    settled_ = true;
    good_ = in_force_;
  }
  Schedule();
}

void LoopTuning::Ramp(std::int64_t k, Controller& controller) noexcept {
  const std::int64_t done = k - ramp_start_ + 1;
  if (done >= ramp_periods_) {
    controller.SetReference(ramp_to_);
    ramping_ = false;
    return;
  }
  const double s = static_cast<double>(done) / static_cast<double>(ramp_periods_);
  controller.SetReference(ramp_from_ + (ramp_to_ - ramp_from_) * s);
}

std::uint32_t LoopTuning::Tripped(std::int64_t k) noexcept {
  (void)k;
  return settled_ ? 0u : in_force_.request;
}

void LoopTuning::Rearm(std::int64_t k, Controller& controller, Supervisor& supervisor) noexcept {
  in_force_ = good_;
  changed_at_ = k;
  settled_ = true;
  ramping_ = false;
  controller.Retune(good_.Law(std::numeric_limits<double>::infinity()));
  supervisor.SetLimits(good_.limits);
  Schedule();
}

}  // namespace cpdip
