#pragma once
/// @file
/// Replanning a swing-up while it runs (docs/swingup.md, "Replanning"): from
/// the controller's estimate at period k, a plan to the upright rest warm
/// from the plan in use (PlanRequest::start, warm_offset_s), its schedule of
/// time-varying gains (TrackPlan), sample 0 at period k. The simulator asks
/// it at fixed periods and switches latency later (sim/simulator.hpp's
/// Replanning); a real-time loop asks it on a thread of its own.

#include <cstdint>
#include <memory>

#include "cpdip/model/rig.hpp"
#include "cpdip/sim/simulator.hpp"
#include "cpdip/swingup/dynamics.hpp"
#include "cpdip/swingup/plan.hpp"
#include "cpdip/swingup/setup.hpp"

namespace cpdip::swingup {

class Replanner final : public ScheduleSource {
 public:
  /// `rig`: the controller's model of the rig (not the plant's: the
  /// controller does not know it); `first` and `schedule`: the plan the
  /// controller starts with and its schedule, sample 0 in period 0.
  Replanner(const Rig& rig, const SwingupSpec& spec, std::shared_ptr<const swingup::Plan> first,
            std::shared_ptr<const TrackingSchedule> schedule);

  /// The estimate of period k predicted `latency` periods on (Predict), a
  /// plan from there over the spec's horizon, and its schedule, sample 0 in
  /// period k + latency; null when the horizon left is under the spec's
  /// minimum, the estimate is not finite, or IPOPT finds no plan within the
  /// limits.
  std::shared_ptr<const TrackingSchedule> Plan(const State& estimate, std::int64_t k,
                                               std::int64_t latency) override;
  void Switched(bool switched) override;

  /// Where the estimate `x` of period k will be `periods` periods on: the
  /// model (swingup/dynamics.hpp, RK4 at four steps a period) under the
  /// schedule in use, u_j = sat(u_plan_j - K_j (x_j - x_plan_j)) held over
  /// each period (the stationary law past the schedule's end is not
  /// predicted: there the state is held).
  State Predict(const State& x, std::int64_t k, std::int64_t periods) const;

 private:
  Rig rig_;
  DriveModel model_;  // the planner's model of rig_, for the prediction
  SwingupSpec spec_;
  double period_s_ = 1e-3, first_duration_s_ = 0.0;
  std::shared_ptr<const swingup::Plan> in_use_, last_;
  std::shared_ptr<const TrackingSchedule> in_use_schedule_, last_schedule_;
  std::int64_t in_use_origin_ = 0, last_origin_ = 0;
};

/// The source `config.replanning` makes for each run: a Replanner for the
/// controller's model rig (ControllerSettings::model_rig, else the plant's)
/// from the first plan and its schedule.
Replanning ReplanningFor(const SwingupSpec& spec, std::shared_ptr<const swingup::Plan> first,
                         std::shared_ptr<const TrackingSchedule> schedule);

}  // namespace cpdip::swingup
