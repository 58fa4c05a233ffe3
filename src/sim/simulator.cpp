#include "cpdip/sim/simulator.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <map>
#include <mutex>
#include <numbers>
#include <optional>
#include <string>
#include <system_error>
#include <thread>
#include <tuple>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

#include "cpdip/control/kalman.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/core/units.hpp"
#include "cpdip/loop/period.hpp"

namespace cpdip {

namespace {

// the rig the controller is built for
const Rig& ModelRig(const SimulationConfig& c) {
  return c.controller.model_rig ? *c.controller.model_rig : c.rig;
}

// EffectiveControllerParams but the estimator's constants (a DARE to design)
ControllerParams ParamsWithoutEstimator(const SimulationConfig& c) {
  const ControllerSettings& s = c.controller;
  ControllerParams p = ControllerParams::FromRig(ModelRig(c));
  p.K = s.K;
  p.x_ref = s.x_ref;
  p.period_s = s.period_s;
  p.max_slew_v_per_s = s.max_slew_v_per_s;
  p.test_signal = s.test_signal;
  p.tracking = s.tracking;
  p.catch_region = s.catch_region;
  p.filters.cart_cutoff_hz = s.cart_cutoff_hz.value_or(p.filters.cart_cutoff_hz);
  p.filters.link_cutoff_hz = s.link_cutoff_hz.value_or(p.filters.link_cutoff_hz);
  p.filters.damping = s.damping.value_or(p.filters.damping);
  p.max_voltage_v = s.max_voltage_v.value_or(p.max_voltage_v);
  if (c.ideal) {
    // the ideal loop: the same law on the exact state, nothing else
    p.full_state = true;
    p.max_voltage_v = std::numeric_limits<double>::infinity();
    p.max_slew_v_per_s = std::numeric_limits<double>::infinity();
    p.test_signal = TestSignal{};
    return p;
  }
  p.estimator = s.estimator;
  return p;
}

// whether the run's controller needs an estimator model designed for it
bool NeedsEstimatorModel(const SimulationConfig& c) {
  return !c.ideal && c.controller.estimator != EstimatorKind::kFilters;
}

std::shared_ptr<const EstimatorModel> DesignEstimatorFor(const SimulationConfig& c) {
  const ControllerSettings& s = c.controller;
  const Rig& rig = ModelRig(c);
  return std::make_shared<const EstimatorModel>(DesignEstimatorModel(
      rig, s.period_s, s.estimator, s.process_noise,
      s.measurement_noise.value_or(DefaultMeasurementNoise(rig, c.noise_variance))));
}

// what an estimator's design depends on, exactly: every number of the rig
// (its schema's keys), the period, the kind and both noises, as hex floats
std::string EstimatorKey(const SimulationConfig& c) {
  std::string key;
  for (const SectionSpec& section : RigSchema()) {
    for (const FieldSpec& f : section.fields) {
      if (f.kind == FieldKind::kText || f.kind == FieldKind::kTextList) continue;
      std::visit(
          [&key](const auto& v) {
            using T = std::decay_t<decltype(v)>;
            if constexpr (std::is_same_v<T, double>) {
              key += fmt::format("{:a};", v);
            } else if constexpr (std::is_same_v<T, std::string>) {
              key += v + ";";
            } else if constexpr (std::is_same_v<T, std::int64_t> || std::is_same_v<T, bool>) {
              key += fmt::format("{};", v);
            }
          },
          f.get(ModelRig(c)));
    }
  }
  const ControllerSettings& s = c.controller;
  key += fmt::format("|{:a}|{}|", s.period_s, static_cast<int>(s.estimator));
  if (s.process_noise) {
    for (double w : *s.process_noise) key += fmt::format("{:a},", w);
  }
  const Eigen::Vector3d v =
      s.measurement_noise.value_or(DefaultMeasurementNoise(ModelRig(c), c.noise_variance));
  key += "|";
  for (double x : v) key += fmt::format("{:a},", x);
  return key;
}

// ValidateSimulation's checks of everything but the controller's parameters
void ValidateShape(const SimulationConfig& c);

}  // namespace

ControllerParams EffectiveControllerParams(const SimulationConfig& c) {
  ControllerParams p = ParamsWithoutEstimator(c);
  if (NeedsEstimatorModel(c)) p.estimator_model = DesignEstimatorFor(c);
  return p;
}

int DriveDelayPeriods(const SimulationConfig& c) {
  // the rig's dead time and the scenario's on one delay line
  const double delay = c.rig.actuator.delay_s + c.drive_delay_s;
  if (c.ideal || !(delay > 0.0)) return 0;
  const double n = delay / c.controller.period_s;
  return std::isfinite(n) && n < 1e6 ? static_cast<int>(std::llround(n)) : -1;
}

SimulatedPlantParams EffectivePlantParams(const SimulationConfig& c) {
  SimulatedPlantParams p;
  p.rig = c.rig;
  p.form = c.plant;
  p.integrator = c.integrator;
  p.substeps = c.substeps;
  p.ideal = c.ideal;
  p.noise_variance = c.noise_variance;
  p.force_pulse = c.ideal ? ForcePulse{} : c.force_pulse;
  p.computation_delay_s = c.computation_delay_s;
  p.command_delay_periods = DriveDelayPeriods(c);
  p.command_noise_v = c.ideal ? 0.0 : c.command_noise_v;
  p.seed = c.seed;
  return p;
}

double EffectiveRailLimit(const SimulationConfig& c) {
  return c.rail_limit_m.value_or(c.rig.rail.half_travel_m);
}

SupervisorLimits EffectiveSupervisorLimits(const SimulationConfig& c) {
  const SupervisorConfig& s = c.supervisor;
  SupervisorLimits l;
  l.cart_travel_m = s.cart_travel_m.value_or(2.0 * EffectiveRailLimit(c));
  l.angle_window_rad =
      s.angle_window_rad.value_or(std::max(0.5 * std::numbers::pi, 2.0 * c.angle_limit_rad));
  l.cart_rate_m_per_s = s.cart_rate_m_per_s.value_or(l.cart_rate_m_per_s);
  l.link_rate_rad_per_s = s.link_rate_rad_per_s.value_or(l.link_rate_rad_per_s);
  l.stale_after_s = s.stale_after_s.value_or(10.0 * c.controller.period_s);
  l.tracking_error = s.tracking_error.value_or(l.tracking_error);
  return l;
}

TuningModel TuningModelFor(const SimulationConfig& c, const ControllerParams& controller,
                           const SupervisorLimits& limits) {
  const Rig& rig = c.controller.model_rig ? *c.controller.model_rig : c.rig;
  return TuningModel(rig, controller, limits, EffectiveRailLimit(c), rig.actuator.lag_s,
                     c.ideal ? 0 : EffectivePlantParams(c).command_delay_periods, c.tuning);
}

std::vector<std::pair<std::int64_t, TunedSet>> CheckedTuning(const SimulationConfig& c,
                                                             const ControllerParams& controller) {
  std::vector<std::pair<std::int64_t, TunedSet>> out;
  if (c.tuning_changes.empty()) return out;
  const TuningModel model = TuningModelFor(c, controller, EffectiveSupervisorLimits(c));
  TunedSet in_force = model.initial();
  const auto steps = std::lround(c.duration_s / c.controller.period_s);
  std::int64_t last = -1;
  std::uint32_t request = 0;
  for (const ScheduledTuning& change : c.tuning_changes) {
    if (change.period < 0 || change.period > steps || change.period < last) {
      throw InputError(
          fmt::format("a change at period {}: expected periods 0 to {} (the run's), in order",
                      change.period, steps));
    }
    last = change.period;
    const TuningOutcome o = model.Check(in_force, change.set);
    if (!o.accepted) {
      throw InputError(fmt::format("the change at period {}: {}", change.period, o.message));
    }
    in_force = o.set;
    in_force.request = ++request;
    out.emplace_back(change.period, in_force);
  }
  return out;
}

void ValidateSimulation(const SimulationConfig& c) {
  // (the run's shape first: the estimator's design needs a valid period and rig)
  ValidateShape(c);
  EffectiveControllerParams(c).Validate();
}

namespace {

void ValidateShape(const SimulationConfig& c) {
  const auto finite_pos = [](double v) { return v > 0.0 && std::isfinite(v); };
  if (!finite_pos(c.duration_s) || c.duration_s > 1e6) {
    throw InputError(
        fmt::format("duration {} s: expected a finite duration > 0 (at most 1e6 s)", c.duration_s),
        "duration_s");
  }
  const double ts = c.controller.period_s;
  if (!finite_pos(ts) || ts > c.duration_s) {
    // (a period longer than the run: the duration's, as the message reads)
    throw InputError(fmt::format("sample period {} s: expected > 0 and at most the duration", ts),
                     finite_pos(ts) ? "duration_s" : "controller.period_s");
  }
  // a recorded run keeps every sample (~150 bytes): refuse what no memory holds
  constexpr double kMaxRecorded = 5e7;
  if (c.record && c.duration_s / ts + 1.0 > kMaxRecorded) {
    throw InputError(
        fmt::format(
            "recording {:.3g} samples ({} s at {} s): expected at most {:.0e} (about 7.5 GB); "
            "shorten the run, or run it without recording the trajectory",
            c.duration_s / ts + 1.0, c.duration_s, ts, kMaxRecorded),
        "duration_s");
  }
  if (!c.x0.allFinite()) throw InputError("the initial state must be finite");
  if (!finite_pos(c.angle_limit_rad) || !finite_pos(EffectiveRailLimit(c))) {
    throw InputError("the angle limit and the rail limit must be finite and > 0");
  }
  if (c.controller.tracking && c.plant != PlantForm::kEulerLagrange) {
    throw InputError(
        "a swing-up needs the Euler-Lagrange plant: the Brayton-Moser form holds for |th1|, "
        "|th1 + th2| < pi/2 only");
  }
  if (!(c.drive_delay_s >= 0.0) || !(c.drive_delay_s <= 0.1)) {
    throw InputError(fmt::format("drive delay {} s: expected 0 to 0.1 s", c.drive_delay_s),
                     "drive_delay_s");
  }
  if (const double n = c.drive_delay_s / ts;
      std::abs(n - std::round(n)) > 1e-9 * std::max(1.0, n)) {
    throw InputError(
        fmt::format(
            "drive delay {} s: expected a whole number of sample periods ({} s): {:.4g} is not",
            c.drive_delay_s, ts, n),
        "drive_delay_s");
  }
  if (const double n = c.rig.actuator.delay_s / ts;
      std::abs(n - std::round(n)) > 1e-9 * std::max(1.0, n)) {
    throw InputError(fmt::format(
        "actuator.delay_s = {} s: expected a whole number of the run's periods ({} s): {:.4g} "
        "periods is not",
        c.rig.actuator.delay_s, ts, n));
  }
  if (!(c.command_noise_v >= 0.0) || !std::isfinite(c.command_noise_v)) {
    throw InputError(fmt::format("command noise {} V: expected a finite standard deviation >= 0 V",
                                 c.command_noise_v),
                     "command_noise_v");
  }
  EffectivePlantParams(c).Validate();
  EffectiveSupervisorLimits(c).Validate();
  if (c.replanning) {
    if (!c.controller.tracking) {
      throw InputError("replanning: only a swing-up (a tracked schedule) is replanned");
    }
    if (!c.replanning->make) throw InputError("replanning: no planner given");
    (void)c.replanning->InPeriods(ts);
  }
  if (c.computation_delay_s >= ts) {
    throw InputError(
        fmt::format("computation delay {} s: expected less than the sample period {} s",
                    c.computation_delay_s, ts),
        "computation_delay_s");
  }
  const std::int64_t steps = std::lround(c.duration_s / ts);
  for (std::size_t i = 0; i < c.passed_over.size(); ++i) {
    const PassedOver& p = c.passed_over[i];
    if (p.after < 0 || p.after >= steps || p.periods < 1) {
      throw InputError(fmt::format(
          "periods passed over: {} after period {}: expected at least 1 after a period from 0 "
          "to {} (the run's last but one)",
          p.periods, p.after, steps - 1));
    }
    if (i > 0 && p.after <= c.passed_over[i - 1].after + c.passed_over[i - 1].periods) {
      throw InputError(fmt::format(
          "periods passed over after period {}: expected a period that runs, after {} + {} "
          "passed over",
          p.after, c.passed_over[i - 1].after, c.passed_over[i - 1].periods));
    }
  }
}

}  // namespace

std::pair<std::int64_t, std::int64_t> Replanning::InPeriods(double period_s) const {
  // whole periods to a part in 1e6 (a decimal interval at 1 ms is not exact
  // in binary)
  const auto whole = [period_s](const char* key, double s) {
    const double n = s / period_s;
    if (!std::isfinite(n) || !(n >= 1.0 - 1e-6) || n > 1e9 ||
        std::abs(n - std::round(n)) > 1e-6 * std::max(1.0, n)) {
      throw InputError(
          fmt::format(
              "[swingup] {} = {} s: expected a whole number of the controller's periods ({} s), at "
              "least one",
              key, s, period_s),
          key == std::string_view("replan_interval") ? "replanning.interval_s"
                                                     : "replanning.latency_s");
    }
    return static_cast<std::int64_t>(std::llround(n));
  };
  const std::int64_t every = whole("replan_interval", interval_s);
  const std::int64_t latency = whole("replan_latency", latency_s);
  if (latency > every) {
    throw InputError(
        fmt::format(
            "[swingup] replan_latency = {} s: expected at most replan_interval = {} s (one plan "
            "at a time)",
            latency_s, interval_s),
        "replanning.latency_s");
  }
  return {every, latency};
}

// the text is built only for a fall; during a swing-up the links pass
// through 180 deg: only the rail applies until the catch
std::optional<std::string> FallVerdict(const SimulationConfig& c, const State& x, bool left_domain,
                                       bool swinging) {
  const double th12 = x[1] + x[2];
  if (left_domain) {
    return "the state left the Brayton-Moser domain (|th1| or |th1 + th2| reached pi/2)";
  }
  if (!AllFinite(x)) return "the state is no longer finite";
  if (!swinging && std::abs(x[1]) > c.angle_limit_rad) {
    return fmt::format("|th1| = {:.1f} deg passed the {:.1f} deg limit",
                       std::abs(x[1]) / kRadPerDeg, c.angle_limit_rad / kRadPerDeg);
  }
  if (!swinging && std::abs(th12) > c.angle_limit_rad) {
    return fmt::format("|th1 + th2| = {:.1f} deg passed the {:.1f} deg limit",
                       std::abs(th12) / kRadPerDeg, c.angle_limit_rad / kRadPerDeg);
  }
  if (const double rail = EffectiveRailLimit(c); std::abs(x[0]) > rail) {
    return fmt::format("|x| = {:.3f} m left the rail (+-{} m)", std::abs(x[0]), rail);
  }
  return std::nullopt;
}

namespace {

// One run: a simulated clock over the plant, the controller, the supervisor
// and the recorder. Simulate drives one; SimulateBatch also advances up to
// SimulatedPlant::kLockstepLanes in lockstep (their plants in SIMD lanes).
class Run {
 public:
  // `controller`: EffectiveControllerParams(config), or the same with an
  // estimator model designed once for several runs
  Run(const SimulationConfig& config, const ControllerParams& controller,
      const PeriodObserver* observer = nullptr,
      std::vector<std::pair<std::int64_t, TunedSet>> changes = {})
      : c_(config),
        observer_(observer),
        source_(config.replanning && config.replanning->make ? config.replanning->make(config)
                                                             : nullptr),
        steps_(std::lround(config.duration_s / config.controller.period_s)),
        plant_(EffectivePlantParams(config), config.x0),
        controller_(controller),
        supervisor_(EffectiveSupervisorLimits(config)),
        recorder_(config.record, static_cast<std::size_t>(steps_) + 1, config.controller.x_ref) {
    supervisor_.Arm();  // the simulated operator switches on at t = 0
    if (!changes.empty()) {
      changes_ = std::move(changes);
      tuning_.emplace(
          TuningModelFor(config, controller, EffectiveSupervisorLimits(config)).initial(),
          config.tuning, config.controller.period_s);
    }
    if (source_) {
      std::tie(replan_every_, latency_) = config.replanning->InPeriods(config.controller.period_s);
    }
  }

  // Takes sample k (fall check, one period of the loop, the record); returns
  // whether the plant must now advance a period, and marks the run done if not.
  bool Sample() {
    const double t = static_cast<double>(k_) * c_.controller.period_s;
    const State& x = plant_.state();
    const bool swinging = controller_.params().tracking != nullptr && !controller_.caught();
    if (std::optional<std::string> reason = FallVerdict(c_, x, plant_.left_domain(), swinging)) {
      result_.fell = true;
      result_.fell_at_s = t;
      result_.fell_reason = std::move(*reason);
      done_ = true;
      return false;
    }
    if (pending_ && k_ >= pending_at_) SwitchToPending();
    if (tuning_) {
      // a scheduled change, as RunLoop takes one: whole, before the Step
      // (one proposed in a period passed over is taken in the next that runs)
      while (next_change_ < changes_.size() && changes_[next_change_].first <= k_) {
        tuning_->Apply(changes_[next_change_++].second, k_, controller_, supervisor_);
      }
      tuning_->BeginPeriod(k_, controller_);
    }
    const PeriodResult p = StepPeriod(plant_, controller_, supervisor_, k_ == 0, t);
    if (source_ && k_ > 0 && k_ % replan_every_ == 0 && !pending_ && !controller_.caught() &&
        supervisor_.state() == SupervisorState::kRunning) {
      ++result_.replans;
      pending_ = source_->Plan(p.output.estimate, k_, latency_);
      pending_origin_ = pending_at_ = k_ + latency_;
    }
    if (p.output.planned != nullptr) {
      tracking_error_ = tracking_error_.cwiseMax((x - *p.output.planned).cwiseAbs());
    }
    if (swinging && !result_.caught_at_s && controller_.caught()) result_.caught_at_s = t;
    recorder_.Add(t, x, p.u_v, p.measurement.positions, p.output.estimate,
                  p.output.saturated && supervisor_.state() == SupervisorState::kRunning);
    if (observer_ != nullptr && *observer_) {
      PeriodView v;
      v.k = k_;
      v.t = t;
      v.x = x;
      v.u = p.u_v;
      v.u_controller = p.output.u_v;
      v.measured = p.measurement.positions;
      v.estimate = p.output.estimate;
      v.supervisor = supervisor_.state();
      v.trip = supervisor_.trip().reason;
      v.saturated = p.output.saturated;
      (*observer_)(v);
    }
    done_ = k_ == steps_;
    // a logged overrun: the command held over the periods passed over (at
    // most to the run's last sample, as RunLoop's schedule stops at its end)
    elapse_ = 1;
    if (next_skip_ < c_.passed_over.size() && c_.passed_over[next_skip_].after == k_) {
      const std::int64_t n = std::min<std::int64_t>(c_.passed_over[next_skip_++].periods,
                                                    static_cast<std::int64_t>(steps_) - k_ - 1);
      if (n > 0) {
        controller_.Skip(n);
        result_.skipped_periods += n;
        elapse_ += n;
      }
    }
    k_ += elapse_;
    return !done_;
  }

  void Advance() {
    for (std::int64_t i = 0; i < elapse_; ++i) plant_.Advance(c_.controller.period_s);
  }
  // the plan of period pending_origin_ takes effect now (or is refused)
  void SwitchToPending() {
    const bool switched = controller_.SwitchSchedule(pending_, pending_origin_) != nullptr;
    if (switched) result_.schedule_switches.push_back(k_);
    source_->Switched(switched);
    pending_.reset();
  }
  bool done() const { return done_; }
  SimulatedPlant& plant() { return plant_; }

  SimulationResult Finish() {
    if (supervisor_.tripped()) {
      const Trip& trip = supervisor_.trip();
      result_.tripped = true;
      result_.trip_at_s = trip.t_s;
      result_.trip_reason = std::string(ToString(trip.reason));
      result_.trip_detail = Describe(trip);
    }
    result_.final_state = plant_.state();
    if (controller_.params().tracking) result_.tracking_error_max = tracking_error_;
    result_.summary = recorder_.Finish(result_.fell, c_.controller.period_s);
    result_.trajectory = std::move(recorder_.samples());
    return std::move(result_);
  }

 private:
  const SimulationConfig& c_;
  const PeriodObserver* observer_;
  std::unique_ptr<ScheduleSource> source_;  // with replanning: the run's planner
  // the replanned schedule waiting for its period, and that period
  std::shared_ptr<const TrackingSchedule> pending_;
  std::int64_t pending_origin_ = 0, pending_at_ = 0;
  std::int64_t replan_every_ = 1, latency_ = 1;  // in periods
  const std::int64_t steps_;
  SimulatedPlant plant_;
  Controller controller_;
  Supervisor supervisor_;
  Recorder recorder_;
  std::int64_t k_ = 0;
  bool done_ = false;
  State tracking_error_ = State::Zero();
  SimulationResult result_;
  // scheduled tuning (SimulationConfig::tuning_changes), checked
  std::vector<std::pair<std::int64_t, TunedSet>> changes_;
  std::size_t next_change_ = 0;
  std::optional<LoopTuning> tuning_;
  std::size_t next_skip_ = 0;  // in SimulationConfig::passed_over
  std::int64_t elapse_ = 1;    // periods the plant advances after this sample
};

// runs that may share a lockstep group (with the same sub-steps and period)
bool Lockstep(const SimulationConfig& c) { return EffectivePlantParams(c).ConstantForceRk4(); }

constexpr std::size_t kLanes = SimulatedPlant::kLockstepLanes;

// runs up to kLanes runs with equal sub-steps and periods to their ends
void RunLockstep(std::vector<Run>& runs, double period_s) {
  SimulatedPlant::LockstepGroup group;
  for (;;) {
    std::array<SimulatedPlant*, kLanes> active{};
    std::size_t n = 0;
    for (Run& r : runs) {
      if (!r.done() && r.Sample()) active[n++] = &r.plant();
    }
    if (n == 0) return;
    SimulatedPlant::AdvanceLockstep(std::span<SimulatedPlant* const>(active.data(), n), period_s,
                                    group);
  }
}

}  // namespace

SimulationResult Simulate(const SimulationConfig& c) { return Simulate(c, PeriodObserver{}); }

SimulationResult Simulate(const SimulationConfig& c, const PeriodObserver& observer) {
  ValidateShape(c);
  const ControllerParams controller = EffectiveControllerParams(c);  // designed once
  controller.Validate();
  Run run(c, controller, &observer, CheckedTuning(c, controller));
  while (run.Sample()) run.Advance();
  return run.Finish();
}

std::vector<SimulationResult> SimulateBatch(const std::vector<SimulationConfig>& configs,
                                            int threads) {
  return SimulateBatch(configs, threads, BatchControl{});
}

std::vector<SimulationResult> SimulateBatch(const std::vector<SimulationConfig>& configs,
                                            int threads, const BatchControl& control) {
  // refuse before starting any; each distinct estimator designed once (a
  // Kalman filter's DARE for a whole grid of initial states or gains)
  std::vector<ControllerParams> controllers;
  controllers.reserve(configs.size());
  std::map<std::string, std::shared_ptr<const EstimatorModel>> designed;
  for (std::size_t i = 0; i < configs.size(); ++i) {
    try {
      const SimulationConfig& c = configs[i];
      ValidateShape(c);
      if (!c.tuning_changes.empty()) {
        throw InputError("scheduled tuning changes: only a single simulation applies them");
      }
      if (!c.passed_over.empty()) {
        throw InputError("periods passed over: only a single simulation replays them");
      }
      ControllerParams p = ParamsWithoutEstimator(c);
      if (NeedsEstimatorModel(c)) {
        std::shared_ptr<const EstimatorModel>& model = designed[EstimatorKey(c)];
        if (!model) model = DesignEstimatorFor(c);
        p.estimator_model = model;
      }
      p.Validate();
      controllers.push_back(std::move(p));
    } catch (const InputError& e) {
      throw InputError(configs.size() == 1 ? std::string(e.what())
                                           : fmt::format("run {}: {}", i + 1, e.what()));
    }
  }
  const std::size_t wanted = threads > 0 ? static_cast<std::size_t>(threads)
                                         : std::max(1u, std::thread::hardware_concurrency());
  // work items: lockstep runs in groups of up to kLanes with equal sub-steps
  // and periods; every other run alone. A small batch makes smaller groups,
  // so that every thread has one (the results do not depend on the grouping)
  const std::size_t group_size =
      std::clamp<std::size_t>((configs.size() + wanted - 1) / wanted, 1, kLanes);
  std::vector<std::vector<std::size_t>> items;
  std::map<std::pair<int, double>, std::vector<std::size_t>> open;  // the groups being filled
  for (std::size_t i = 0; i < configs.size(); ++i) {
    if (!Lockstep(configs[i])) {
      items.push_back({i});
      continue;
    }
    std::vector<std::size_t>& group = open[{configs[i].substeps, configs[i].controller.period_s}];
    group.push_back(i);
    if (group.size() == group_size) items.push_back(std::exchange(group, {}));
  }
  for (auto& [key, group] : open) {
    if (!group.empty()) items.push_back(std::move(group));
  }

  std::vector<SimulationResult> out(configs.size());
  // no more threads than work items
  const std::size_t n = std::max<std::size_t>(1, std::min(wanted, items.size()));
  std::atomic<std::size_t> next{0};
  std::atomic<bool> failed{false};
  std::exception_ptr error;
  std::mutex error_mutex;
  const auto worker = [&] {
    for (std::size_t w = next++; w < items.size() && !failed; w = next++) {
      const std::vector<std::size_t>& item = items[w];
      if (control.stop != nullptr && control.stop->load(std::memory_order_relaxed)) {
        for (std::size_t i : item) out[i].skipped = true;
        continue;
      }
      try {
        if (!Lockstep(configs[item[0]])) {
          Run run(configs[item[0]], controllers[item[0]]);
          while (run.Sample()) run.Advance();
          out[item[0]] = run.Finish();
        } else {
          std::vector<Run> runs;
          runs.reserve(item.size());
          for (std::size_t i : item) runs.emplace_back(configs[i], controllers[i]);
          RunLockstep(runs, configs[item[0]].controller.period_s);
          for (std::size_t j = 0; j < item.size(); ++j) out[item[j]] = runs[j].Finish();
        }
        if (control.progress) control.progress(item.size());
      } catch (...) {
        // the first failure reaches the caller; the other workers stop
        const std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        failed = true;
      }
    }
  };
  std::vector<std::thread> pool;
  try {
    for (std::size_t i = 1; i < n; ++i) pool.emplace_back(worker);
  } catch (const std::system_error&) {
    // the system gave fewer threads than asked: the ones started do the work
  }
  worker();
  for (std::thread& t : pool) t.join();
  if (error) std::rethrow_exception(error);
  return out;
}

}  // namespace cpdip
