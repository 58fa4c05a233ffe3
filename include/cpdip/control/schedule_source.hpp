#pragma once
/// @file
/// What plans a running swing-up again (swingup/replan.hpp's Replanner),
/// asked by the simulator (sim/simulator.hpp's Replanning) and, on a thread
/// of its own, by the real-time loop (runtime/planner_thread.hpp).

#include <cstdint>
#include <memory>

#include "cpdip/control/laws.hpp"
#include "cpdip/core/types.hpp"

namespace cpdip {

/// Asked in period k with the controller's estimate of that period and the
/// periods its answer will wait before it takes effect, it answers a
/// schedule whose sample 0 is period k + latency (from the estimate
/// predicted over the wait), or null (the schedule in use goes on). One
/// thread at a time calls it.
class ScheduleSource {
 public:
  virtual ~ScheduleSource() = default;
  /// A schedule from `estimate`, the controller's estimate in period `k`
  /// (counted from the switch-on), its sample 0 in period k + latency;
  /// null: none.
  virtual std::shared_ptr<const TrackingSchedule> Plan(const State& estimate, std::int64_t k,
                                                       std::int64_t latency) = 0;
  /// Whether the last schedule Plan gave was switched to (a later plan is
  /// warm from the one in use, and measured from its start).
  virtual void Switched(bool switched) = 0;
};

}  // namespace cpdip
