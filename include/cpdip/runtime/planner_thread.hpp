#pragma once
/// @file
/// A swing-up replanned in real time (docs/swingup.md, "Replanning"; the
/// simulator's Replanning in sim/simulator.hpp is the same algorithm): the
/// loop asks for a plan from the estimate of period k, a thread of its own
/// runs the ScheduleSource (IPOPT), and the loop takes the schedule in
/// period k + latency if it is ready by then. A schedule not ready in its
/// period is not switched to: the one in use goes on, and the late plan is
/// dropped when it comes. The loop never waits for the planner.
///
/// One request is in flight at a time. Who owns the shared slots is told by
/// one atomic phase, so that neither side locks:
///
///   idle   --loop: Ask-->       asked  (the request written; the planner wakes)
///   asked  --planner: done-->   done   (the answer written; the loop's again)
///   asked  --loop: too late-->  late   (the planner drops its answer, then idle)
///   done   --loop: Poll-->      idle   (the answer taken, the replaced schedule
///                                       left for the planner to free)
///
/// The loop's side (Ask, Poll) is noexcept, allocation-free and wait-free:
/// it releases no memory (a replaced schedule is freed on the planner's
/// thread) and only wakes the planner (a futex wake, which never blocks).

#include <pthread.h>

#include <atomic>
#include <cstdint>
#include <memory>
#include <vector>

#include "cpdip/control/controller.hpp"
#include "cpdip/control/schedule_source.hpp"

namespace cpdip::rt {

class PlannerThread {
 public:
  /// What Poll did in a period.
  enum class Outcome : std::uint8_t {
    kNone,      ///< no answer due in this period
    kSwitched,  ///< the new schedule is in use from this period
    kRefused,   ///< ready, but the controller refused it (caught already, or out of range)
    kLate,      ///< not ready in its period: the schedule in use goes on
    kNoPlan,    ///< the planner found none (the schedule in use goes on)
  };

  /// Starts the planner's thread (SCHED_OTHER, on `cpus`; empty: anywhere).
  /// `latency`: periods from a request to its answer's period (>= 1).
  /// InputError when the thread cannot be started.
  PlannerThread(std::shared_ptr<ScheduleSource> source, std::int64_t latency,
                const std::vector<int>& cpus);
  /// Stops the thread, after the plan it is running (if any) ends.
  ~PlannerThread();
  PlannerThread(const PlannerThread&) = delete;
  PlannerThread& operator=(const PlannerThread&) = delete;

  /// The loop, after the Step of controller period k: a plan from
  /// `estimate`, due in period k + latency. False (nothing asked) while a
  /// request is in flight or the planner is still dropping a late answer.
  bool Ask(const State& estimate, std::int64_t k) noexcept;
  /// The loop, before the Step of the controller's next period p: the
  /// answer due in a period <= p switched to (Controller::SwitchSchedule,
  /// sample 0 in the period it was due) when ready, else given up.
  Outcome Poll(Controller& controller) noexcept;
  /// A request is in flight (asked, not yet switched to or given up).
  bool in_flight() const noexcept { return in_flight_; }
  /// The period the answer in flight is due in.
  std::int64_t due() const noexcept { return origin_; }

 private:
  enum Phase : int { kIdle, kAsked, kDone, kDropping, kStop };
  static void* Main(void* self) noexcept;
  void Run() noexcept;
  // the feedback told to the source, the replaced schedule freed
  void Acknowledge() noexcept;

  std::shared_ptr<ScheduleSource> source_;
  std::int64_t latency_ = 1;
  std::atomic<int> phase_{kIdle};
  // the request (written by the loop in idle, read by the planner in asked)
  State estimate_ = State::Zero();
  std::int64_t k_ = 0;
  // the answer (written by the planner in asked, taken by the loop in done)
  std::shared_ptr<const TrackingSchedule> answer_;
  // the loop's feedback on the last answer, for the planner to act on at the
  // next request (or at the end): whether switched to, and the schedule the
  // switch replaced (or the answer refused), freed on the planner's thread
  enum class Feedback : std::uint8_t { kNone, kSwitched, kRefused } feedback_ = Feedback::kNone;
  std::shared_ptr<const TrackingSchedule> retired_;
  // the loop's own
  bool in_flight_ = false;
  std::int64_t origin_ = 0;
  pthread_t thread_{};
};

}  // namespace cpdip::rt
