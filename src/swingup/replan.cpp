#include "cpdip/swingup/replan.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "cpdip/core/error.hpp"
#include "cpdip/model/euler_lagrange.hpp"
#include "cpdip/numerics/rk4.hpp"
#include "cpdip/swingup/dynamics.hpp"
#include "cpdip/swingup/tracking.hpp"

namespace cpdip::swingup {

Replanner::Replanner(const Rig& rig, const SwingupSpec& spec,
                     std::shared_ptr<const swingup::Plan> first,
                     std::shared_ptr<const TrackingSchedule> schedule)
    : rig_(rig),
      model_(DriveModel::Of(EulerLagrangeModel(rig))),
      spec_(spec),
      in_use_(std::move(first)),
      in_use_schedule_(std::move(schedule)) {
  if (!in_use_ || !in_use_->feasible || !in_use_schedule_) {
    throw InputError("swing-up replanning: the first plan is not feasible: nothing to replan");
  }
  period_s_ = in_use_schedule_->period_s;
  first_duration_s_ = in_use_->duration_s;
}

State Replanner::Predict(const State& x0, std::int64_t k, std::int64_t periods) const {
  const TrackingSchedule& s = *in_use_schedule_;
  const double u_max = rig_.actuator.max_voltage_v;
  constexpr int kSubsteps = 4;
  const double h = period_s_ / kSubsteps;
  State x = x0;
  for (std::int64_t j = 0; j < periods; ++j) {
    const std::int64_t i = k + j - in_use_origin_;
    if (i < 0 || i >= s.samples()) break;  // (past the schedule: held)
    const auto n = static_cast<std::size_t>(i);
    const double u = std::clamp(s.u[n] - s.K[n].dot(x - s.x[n]), -u_max, u_max);
    const auto f = [&](const State& y) { return State(model_.Derivative<double>(y, u)); };
    for (int m = 0; m < kSubsteps; ++m) x = Rk4Step(f, x, h);
  }
  return x;
}

std::shared_ptr<const TrackingSchedule> Replanner::Plan(const State& estimate, std::int64_t k,
                                                        std::int64_t latency) {
  last_.reset();
  last_schedule_.reset();
  const std::int64_t origin = k + latency;
  const double offset = static_cast<double>(origin - in_use_origin_) * period_s_;
  const double left = in_use_->duration_s - offset;
  if (!estimate.allFinite() || !(offset > 0.0) || left < spec_.min_horizon_s) return nullptr;
  const State from = Predict(estimate, k, latency);
  if (!from.allFinite()) return nullptr;
  PlanRequest r = spec_.Request(rig_);
  r.min_time = false;
  r.start = from;
  r.warm_offset_s = offset;
  r.duration_s = left;  // (Horizon::kRemaining, the one policy)
  // the first plan's density of intervals (a shorter plan, fewer: faster)
  r.intervals =
      std::max(10, static_cast<int>(std::ceil(spec_.intervals * r.duration_s / first_duration_s_)));
  auto plan = std::make_shared<swingup::Plan>(PlanSwingUp(rig_, r, in_use_.get()));
  if (!plan->feasible) return nullptr;
  std::shared_ptr<TrackingSchedule> schedule;
  try {
    schedule = TrackPlan(rig_, *plan, spec_.Weights(rig_));
  } catch (const NumericalError&) {
    return nullptr;  // (a recursion that diverged: the schedule in use goes on)
  }
  schedule->filter_tracking_error = spec_.filter_tracking_error;
  last_ = std::move(plan);
  last_schedule_ = schedule;
  last_origin_ = origin;
  return schedule;
}

void Replanner::Switched(bool switched) {
  if (switched && last_) {
    in_use_ = last_;
    in_use_schedule_ = last_schedule_;
    in_use_origin_ = last_origin_;
  }
}

Replanning ReplanningFor(const SwingupSpec& spec, std::shared_ptr<const swingup::Plan> first,
                         std::shared_ptr<const TrackingSchedule> schedule) {
  Replanning r;
  r.interval_s = spec.replan_interval_s;
  r.latency_s = spec.replan_latency_s;
  r.make = [spec, first = std::move(first),
            schedule = std::move(schedule)](const SimulationConfig& c) {
    return std::make_unique<Replanner>(c.controller.model_rig.value_or(c.rig), spec, first,
                                       schedule);
  };
  return r;
}

}  // namespace cpdip::swingup
