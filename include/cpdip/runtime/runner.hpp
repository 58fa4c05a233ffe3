#pragma once
/// @file
/// The real-time loop: loop/period.hpp's read -> controller -> supervisor ->
/// write on a wall clock, against a LoopPlant (the simulated rig in process,
/// or a plant on the network). docs/realtime.md describes it for users.
///
/// Period k has the absolute deadline t0 + k Ts (CLOCK_MONOTONIC). Each period:
///
///   sleep until the deadline; latency = wake - deadline
///   a simulated rig advances to the deadline (held by hand until armed)
///   m = plant.Read()      (a silent network plant: the controller's prediction,
///                          x̂_{k+1} = Ad x̂_k + Bd u_k, for up to `silence_limit` periods)
///   out = controller.Step(m); u = supervisor.Update(m, out); plant.Write(u);
///   controller.Applied(u)
///   compute = write done - read start; one cycle record to the log's ring
///   done after the next deadline: an overrun, counted; the schedule moves on
///   to the next deadline still ahead (whole periods skipped);
///   `max_overruns` in a row trip the supervisor.
///
/// Arming: immediately, or (kAuto) once the estimated link angles |th1| and
/// |th1 + th2| stay within `arm_window_rad` for `arm_hold_s` (an operator
/// lifting the links by hand). A swing-up (a controller with a schedule)
/// starts from its plan's first state instead, hanging: kAuto arms once
/// the measured th1 and th1 + th2 are within `arm_window_rad` of the plan's
/// and have moved less than `arm_rest_rad` (1.5 deg) for `arm_hold_s` (the links at
/// rest); until then the controller is held at its first period, so the
/// swing starts in the period that arms. Skipped deadlines move the
/// schedule on (Controller::Skip), and a silent plant is predicted as the
/// plan plus the last measured deviation from it. The run ends at its duration, at a stop request
/// (a signal: 0 V at once, one last cycle record with the 0 V command) or at
/// a trip (0 V, latched, the reason kept). A replanned swing-up asks its
/// planner (runtime/planner_thread.hpp) after the Step of every
/// `replan_every`-th period and switches to the answer before the Step of
/// the period it is due in, if ready. Nothing in the loop allocates, locks
/// a contended mutex, logs or does I/O beyond the plant's own.

#include <Eigen/Core>
#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cpdip/control/controller.hpp"
#include "cpdip/control/schedule_source.hpp"
#include "cpdip/loop/supervisor.hpp"
#include "cpdip/runtime/log.hpp"
#include "cpdip/runtime/loop_plant.hpp"
#include "cpdip/runtime/realtime.hpp"
#include "cpdip/runtime/tuner.hpp"

namespace cpdip::rt {

enum class ArmMode { kImmediate, kAuto };

struct RunnerConfig {
  ControllerParams controller;
  SupervisorLimits limits;
  double duration_s = 10.0;  ///< periods run: round(duration / Ts)
  ArmMode arm = ArmMode::kImmediate;
  double arm_window_rad = 0.08726646259971647;  ///< 5 deg around upright
  double arm_hold_s = 0.1;                      ///< within the window this long
  /// a swing-up: at rest = moved less than this from where the wait began,
  /// 1.5 deg: Fig 7's 3 mrad noise on a link stays below it at 5 sigma of a
  /// difference, a swing of 3 deg or more passes it within 100 ms
  double arm_rest_rad = 0.02617993877991494;
  int max_overruns = 20;   ///< consecutive late periods that trip (>= 1)
  int silence_limit = 20;  ///< periods a silent plant is bridged by prediction (>= 0)
  /// The prediction over one period, about upright: x_{k+1} = Ad x_k + Bd u_k
  /// (the linearised rig with its drive, zero-order hold at Ts).
  Eigen::Matrix<double, 6, 6> predict_A = Eigen::Matrix<double, 6, 6>::Identity();
  Eigen::Matrix<double, 6, 1> predict_B = Eigen::Matrix<double, 6, 1>::Zero();
  /// A swing-up replanned as it runs (docs/swingup.md, "Replanning"; null:
  /// its one schedule throughout): after the Step of each controller period
  /// k > 0 that is a multiple of `replan_every`, while swinging, `replanner`
  /// is asked on a thread of its own (PlannerThread) from the estimate of
  /// period k, and its schedule is switched to in period k + `replan_latency`
  /// if ready by then. Both in periods, 1 <= latency <= every.
  std::shared_ptr<ScheduleSource> replanner;
  std::int64_t replan_every = 0, replan_latency = 0;
  /// the cores the helper threads (the planner) may run on; empty: any
  std::vector<int> helper_cpus;
  /// Tuning while it runs (docs/tuning.md; null: none): a set the tuner
  /// accepted is taken before the Step of the next period, whole; a trip
  /// within [tuning] revert_within_s of it reverts to the last good set.
  std::shared_ptr<Tuner> tuner;
  /// A session: a trip latches 0 V as always, then instead of ending the
  /// run the links are put back (a simulated rig's operator lifts them to
  /// the run's start; a real rig's does it by hand), the trip is cleared
  /// once the estimate passes every check, and the loop arms again as
  /// `arm` says, on the last good set.
  bool rearm = false;
  /// InputError naming what is wrong.
  void Validate() const;
};

/// Ad, Bd of RunnerConfig for a rig: the Euler-Lagrange linearisation about
/// upright, the drive's volts-to-force law (its derivatives at rest), ZOH at Ts.
void SetPrediction(RunnerConfig& config, const Rig& rig);

enum class StoppedBy { kDuration, kSignal, kTrip };
std::string_view ToString(StoppedBy s);

struct RunnerResult {
  std::uint64_t cycles = 0;     ///< periods from the start: executed + skipped
  std::uint64_t executed = 0;   ///< periods run
  std::uint64_t overruns = 0;   ///< periods that ended after the next deadline
  std::uint64_t skipped = 0;    ///< deadlines passed over after overruns (within the run)
  std::uint64_t predicted = 0;  ///< periods run on the prediction (a silent plant)
  std::optional<double> armed_at_s;
  Trip trip;  ///< reason kNone when none
  StoppedBy stopped_by = StoppedBy::kDuration;
  Histogram latency, compute;
  PacketCounts packets;
  Range x_m, th1_rad, th2_rad, u_v;  ///< as measured (and commanded), from the first measurement
  /// a swing-up: the largest |estimate - plan| per coordinate over the
  /// measured periods that tracked the plan (absent without a schedule)
  std::optional<State> tracking_error_max;
  std::optional<double> caught_at_s;  ///< a swing-up: the first period of the stationary law
  /// a replanned swing-up (RunnerConfig::replanner): the plans asked, and
  /// what became of them in their periods (a plan still running at the
  /// run's end is in none); a request not made because one was still in
  /// flight, `busy`
  struct Replans {
    std::uint64_t asked = 0, switched = 0, refused = 0, late = 0, no_plan = 0, busy = 0;
    /// the controller periods (since the swing began) that switched
    std::vector<std::int64_t> switched_at;
  } replans;
  State last_estimate = State::Zero();  ///< the controller's estimate at the last period run
  /// a tuned run (RunnerConfig::tuner): the sets taken, the trips that
  /// reverted one, the re-arms of a session, the trips of the run (the
  /// last in `trip`)
  struct Tuning {
    std::uint64_t applied = 0, reverted = 0, rearms = 0, trips = 0;
    std::uint32_t in_force = 0;  ///< the request in force at the end (0: the start's)
    std::uint32_t last_reverted = 0;
    std::int64_t last_applied_at = -1;  ///< the period the last set took effect
    Trip last_trip;                     ///< a session's last trip (reason kNone: none)
  } tuning;
};

/// A second consumer of the loop's cycle records besides the log (the live
/// view): called on the loop's thread once per period, so it must not block,
/// lock or allocate (a lock-free ring that drops when full, say).
class CycleTap {
 public:
  virtual ~CycleTap() = default;
  virtual void Push(const runlog::CycleRecord& cycle) noexcept = 0;
};

/// Runs the loop on the calling thread, which the caller has made real-time
/// (ApplyRealtime) before starting the log's writer, so that the writer's
/// thread does not inherit the loop's core.
/// `log` and `tap` may be null; `stop` is polled once per period (a signal
/// handler, or the live view's stop button, sets it).
/// `result` is filled as the run goes (its histograms are allocated by the
/// caller, outside the loop).
void RunLoop(const RunnerConfig& config, LoopPlant& plant, runlog::Writer* log,
             const std::atomic<bool>* stop, RunnerResult& result, CycleTap* tap = nullptr);

}  // namespace cpdip::rt
