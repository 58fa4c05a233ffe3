#include "cpdip/swingup/setup.hpp"

#include <fmt/format.h>

#include <numbers>

#include "cpdip/core/error.hpp"
#include "cpdip/swingup/catch.hpp"
#include "cpdip/swingup/replan.hpp"

namespace cpdip::swingup {

PlanRequest SwingupSpec::Request(const Rig& rig) const {
  PlanRequest r;
  r.duration_s = duration_s;
  r.min_time = min_time;
  r.intervals = intervals;
  r.limits = LimitsOf(rig);
  r.limits.max_link_rate_rad_s = max_link_rate_rad_s;
  r.limits.max_cart_speed_m_s = max_cart_speed_m_s;
  r.limits.rail_margin_m = rail_margin_m;
  r.limits.max_voltage_v *= voltage_headroom;
  return r;
}

double SwingupSpec::DefaultR(const Rig& rig) {
  const ActuatorParams& a = rig.actuator;
  const double n_per_v =
      a.model == ActuatorModel::kSpeed ? a.speed_loop_gain * a.speed_per_volt : a.newton_per_volt;
  return kForceWeight * n_per_v * n_per_v;
}

TrackingWeights SwingupSpec::Weights(const Rig& rig) const {
  TrackingWeights w = TrackingWeights::Paper();
  if (q) w.Q = q->asDiagonal();
  w.R = r ? *r : DefaultR(rig);
  return w;
}

SwingupBuild BuildSwingup(const Rig& rig, const SwingupSpec& spec) {
  if (!(spec.settle_s >= 0.0) || !(spec.settle_s <= 1e4)) {
    throw InputError(fmt::format("swing-up: settle = {} s: expected 0 .. 1e4 s", spec.settle_s));
  }
  if (spec.replan_interval_s != 0.0 &&
      !(spec.replan_interval_s > 0.0 && spec.replan_interval_s <= 1e4)) {
    throw InputError(fmt::format(
        "swing-up: replan_interval = {} s: expected 0 (none) or a whole number of periods > 0",
        spec.replan_interval_s));
  }
  if (!(spec.min_horizon_s > 0.0) || !(spec.min_horizon_s <= 1e4)) {
    throw InputError(
        fmt::format("swing-up: min_horizon = {} s: expected > 0 s", spec.min_horizon_s));
  }
  if (!(spec.tracking_bound.array() > 0.0).all()) {
    throw InputError("swing-up: every tracking bound must be > 0 (inf: none)");
  }
  SwingupBuild b;
  b.plan = PlanSwingUp(rig, spec.Request(rig));
  if (!b.plan.feasible) {
    throw InputError(fmt::format(
        "swing-up: no plan within the rig's limits for \"{}\" (IPOPT: {}); `cpdip swingup plan "
        "--params RIG` says what voltage or rail would do",
        rig.name, b.plan.solver.status));
  }
  std::shared_ptr<TrackingSchedule> schedule = TrackPlan(rig, b.plan, spec.Weights(rig));
  schedule->filter_tracking_error = spec.filter_tracking_error;
  b.schedule = std::move(schedule);
  return b;
}

std::optional<SwingupSpec::Horizon> ParseHorizon(std::string_view name) {
  if (name == "remaining") return SwingupSpec::Horizon::kRemaining;
  return std::nullopt;
}

std::string_view ToString(SwingupSpec::Horizon h) {
  (void)h;  // (one policy so far)
  return "remaining";
}

void UseSwingup(SimulationConfig& c, const SwingupSpec& spec, const SwingupBuild& b) {
  c.controller.tracking = b.schedule;
  c.supervisor.tracking_error = spec.tracking_bound;
  c.controller.catch_region =
      spec.early_catch ? FindCatchRegion(c, CatchCriterion()).half_widths : State::Zero();
  if (spec.replan_interval_s > 0.0) {
    c.replanning = ReplanningFor(spec, std::make_shared<const Plan>(b.plan), b.schedule);
  } else {
    c.replanning.reset();
  }
}

Plan ApplySwingup(SimulationConfig& c, const SwingupSpec& spec) {
  SwingupBuild b = BuildSwingup(c.rig, spec);
  UseSwingup(c, spec, b);
  c.x0 = b.plan.x.front();
  c.duration_s = b.plan.duration_s + spec.settle_s;
  return std::move(b.plan);
}

void ReplanSwingup(SimulationConfig& c, const SwingupSpec& spec) {
  UseSwingup(c, spec, BuildSwingup(c.rig, spec));
}

}  // namespace cpdip::swingup
