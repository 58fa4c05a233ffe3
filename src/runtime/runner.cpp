#include "cpdip/runtime/runner.hpp"

#include "cpdip/control/kalman.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <exception>

#include "cpdip/core/error.hpp"
#include "cpdip/model/euler_lagrange.hpp"
#include "cpdip/numerics/linear_response.hpp"
#include "cpdip/plant/actuator.hpp"
#include "cpdip/runtime/planner_thread.hpp"

namespace cpdip::rt {

std::string_view ToString(StoppedBy s) {
  switch (s) {
    case StoppedBy::kDuration:
      return "duration";
    case StoppedBy::kSignal:
      return "signal";
    case StoppedBy::kTrip:
      return "trip";
  }
  return "?";
}

void RunnerConfig::Validate() const {
  controller.Validate();
  limits.Validate();
  // the deadlines k Ts, in ns, stay far inside int64 (1e8 s: three years)
  if (!(duration_s > 0.0) || !(duration_s <= 1e8)) {
    throw InputError(
        fmt::format("--duration {}: expected a duration > 0 s, at most 1e8 s", duration_s));
  }
  if (!(arm_rest_rad > 0.0) || !std::isfinite(arm_rest_rad)) {
    throw InputError(
        fmt::format("arming rest tolerance {} rad: expected a finite value > 0", arm_rest_rad));
  }
  if (!(arm_window_rad > 0.0) || !(arm_window_rad <= 1.5707963267948966)) {
    throw InputError(
        fmt::format("arming window {} rad: expected 0 < window <= pi/2", arm_window_rad));
  }
  if (!(arm_hold_s >= 0.0) || !std::isfinite(arm_hold_s)) {
    throw InputError(fmt::format("arming hold {} s: expected a finite time >= 0", arm_hold_s));
  }
  if (max_overruns < 1) {
    throw InputError(fmt::format("--max-overruns {}: expected at least 1", max_overruns));
  }
  if (silence_limit < 0) {
    throw InputError(fmt::format("--silence-limit {}: expected 0 or more periods", silence_limit));
  }
  if (!predict_A.allFinite() || !predict_B.allFinite()) {
    throw InputError("the prediction model is not finite");
  }
  if (replanner) {
    if (controller.tracking == nullptr) {
      throw InputError("replanning: only a swing-up (a tracked schedule) is replanned");
    }
    if (!(replan_every >= 1 && replan_latency >= 1 && replan_latency <= replan_every)) {
      throw InputError(
          fmt::format("replanning every {} periods, latency {}: expected 1 <= latency <= interval",
                      replan_every, replan_latency));
    }
  }
}

void SetPrediction(RunnerConfig& config, const Rig& rig) {
  // the upright linearisation with the drive folded in, ZOH at Ts (the
  // Kalman filter's model too)
  const SampledModel m = SampledUprightModel(rig, config.controller.period_s);
  config.predict_A = m.Ad;
  config.predict_B = m.Bd;
}

namespace {

void Replanned(PlannerThread::Outcome o, std::int64_t due, RunnerResult::Replans& r) noexcept {
  switch (o) {
    case PlannerThread::Outcome::kSwitched:
      ++r.switched;
      if (r.switched_at.size() < r.switched_at.capacity()) r.switched_at.push_back(due);
      break;
    case PlannerThread::Outcome::kRefused:
      ++r.refused;
      break;
    case PlannerThread::Outcome::kLate:
      ++r.late;
      break;
    case PlannerThread::Outcome::kNoPlan:
      ++r.no_plan;
      break;
    case PlannerThread::Outcome::kNone:
      break;
  }
}

}  // namespace

void RunLoop(const RunnerConfig& cfg, LoopPlant& plant, runlog::Writer* log,
             const std::atomic<bool>* stop, RunnerResult& r, CycleTap* tap) {
  cfg.Validate();
  Controller controller(cfg.controller);
  Supervisor supervisor(cfg.limits);

  const double ts = cfg.controller.period_s;
  const auto period_ns = static_cast<std::int64_t>(std::llround(ts * 1e9));
  const auto periods =
      std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::llround(cfg.duration_s / ts)));
  const Eigen::Vector3d& res = cfg.controller.resolution;
  const auto push = [log](const runlog::EventRecord& e) {
    if (log) log->Push(e);
  };

  // a replanned swing-up: its planner's thread, and room for every switch
  std::unique_ptr<PlannerThread> planner;
  if (cfg.replanner) {
    planner = std::make_unique<PlannerThread>(cfg.replanner, cfg.replan_latency, cfg.helper_cpus);
    r.replans.switched_at.reserve(
        static_cast<std::size_t>(periods / static_cast<std::uint64_t>(cfg.replan_every) + 1));
  }

  // the first deadline a few periods ahead, so that the set-up is behind us
  const std::int64_t t0 = NowNs() + 5 * period_ns;
  plant.Begin(t0);
  if (cfg.arm == ArmMode::kImmediate) {
    supervisor.Arm();
    r.armed_at_s = 0.0;
    push(runlog::EventRecord{0, 0.0, runlog::EventKind::kArm});
  }

  // a tuned run: the loop's side of the hand-over, its copies made now
  std::optional<LoopTuning> tuning;
  TuningLink* link = cfg.tuner ? &cfg.tuner->link() : nullptr;
  if (link != nullptr) {
    tuning.emplace(cfg.tuner->model().initial(), cfg.tuner->model().settings(), ts);
    link->period_ns.store(period_ns, std::memory_order_release);
    link->epoch_ns.store(t0, std::memory_order_release);
    link->started.store(true, std::memory_order_release);
  }
  // what the loop logs of a change: one record per parameter it changed
  const auto log_change = [&](const TunedSet& from, const TunedSet& to, std::uint32_t changed,
                              std::uint32_t request, TuningVerdict verdict, TuningReason reason,
                              std::uint64_t k, double now) {
    if (log == nullptr) return;
    for (int i = 0; i < kTunableCount; ++i) {
      if ((changed & (1u << i)) == 0) continue;
      runlog::ParamRecord p;
      p.cycle = k;
      p.t_s = now;
      p.request = request;
      p.parameter = static_cast<std::uint16_t>(i);
      p.verdict = static_cast<std::uint8_t>(verdict);
      p.source = static_cast<std::uint8_t>(to.request == request ? to.source : from.source);
      p.reason = static_cast<std::uint16_t>(reason);
      p.count = static_cast<std::uint8_t>(TunableParameters()[static_cast<std::size_t>(i)].size);
      from.Numbers(i, p.old_value);
      to.Numbers(i, p.new_value);
      log->Push(p);
    }
  };
  bool reset_controller = false;  // a session's re-arm: the estimator starts again

  const bool tracking = cfg.controller.tracking != nullptr;
  State deviation = State::Zero();       // a swing-up: the last estimate less its plan
  State tracking_error = State::Zero();  // ... its largest, per coordinate
  Eigen::Vector2d rest_from = Eigen::Vector2d::Zero();  // the links' angles when the wait began
  bool started = false;  // a first measurement has come: the controller runs
  // periods since the last measurement (skipped ones too: silence is time)
  std::uint64_t silent = 0, last_fresh_k = 0;
  int late_in_a_row = 0;
  double within_since = -1.0;  // since when the links are in the window; < 0: not now
  State prediction = State::Zero();
  double last_u = 0.0;
  std::uint64_t k = 0, prev_k = 0;
  while (k < periods) {
    const std::int64_t deadline = t0 + static_cast<std::int64_t>(k) * period_ns;
    SleepUntilNs(deadline);
    const std::int64_t wake = NowNs();
    const bool stopping = stop != nullptr && stop->load(std::memory_order_relaxed);
    const double now_s = static_cast<double>(k) * ts;
    const bool was_tripped = supervisor.tripped();

    // a simulated rig catches up to the deadline (held by hand until armed)
    if (k > 0) {
      try {
        plant.Elapse(static_cast<int>(k - prev_k), ts,
                     supervisor.state() == SupervisorState::kDisarmed ||
                         (cfg.rearm && supervisor.tripped()));
      } catch (const std::exception&) {
        // the simulated rig could not be advanced (its integrator failed)
        supervisor.TripNow(TripReason::kNonFinite, now_s);
      }
    }

    const std::int64_t t_read = NowNs();
    Measurement m = plant.Read();
    const bool fresh = plant.fresh();
    const bool live = supervisor.state() == SupervisorState::kArmed ||
                      supervisor.state() == SupervisorState::kRunning;
    // a replanned schedule due in this period: switched to if ready
    if (planner && planner->in_flight()) {
      const std::int64_t due = planner->due();
      const PlannerThread::Outcome o = planner->Poll(controller);
      if (o != PlannerThread::Outcome::kNone) {
        Replanned(o, due, r.replans);
        push(runlog::EventRecord{k, now_s, runlog::EventKind::kReplan,
                                 static_cast<std::uint16_t>(o), static_cast<double>(due)});
      }
    }
    // a tuned set accepted since the last period: whole, before the Step
    if (link != nullptr) {
      if (const TunedSet* next = link->inbox.Take()) {
        log_change(tuning->in_force(), *next, next->changed, next->request, TuningVerdict::kApplied,
                   TuningReason::kNone, k, now_s);
        tuning->Apply(*next, static_cast<std::int64_t>(k), controller, supervisor);
        link->in_force.store(next->request, std::memory_order_release);
        ++r.tuning.applied;
        r.tuning.in_force = next->request;
        r.tuning.last_applied_at = static_cast<std::int64_t>(k);
      }
      tuning->BeginPeriod(static_cast<std::int64_t>(k), controller);
    }
    ControllerOutput out;
    bool predicted = false;
    if (fresh) {
      if (silent > 0) {
        push(runlog::EventRecord{k, now_s, runlog::EventKind::kSilence, 0, 0.0,
                                 static_cast<double>(silent)});
      }
      silent = 0;
      last_fresh_k = k;
      // (a swing-up waiting to be armed stays at its first period)
      if (!started || reset_controller ||
          (tracking && supervisor.state() == SupervisorState::kDisarmed)) {
        controller.Reset(m);
        reset_controller = false;
      }
      started = true;
      out = controller.Step(m);
      prediction = out.estimate;
      deviation = out.planned ? State(out.estimate - *out.planned) : State::Zero();
      if (out.planned && supervisor.state() != SupervisorState::kDisarmed) {
        tracking_error = tracking_error.cwiseMax(deviation.cwiseAbs());
      }
    } else {
      if (silent == 0) push(runlog::EventRecord{k, now_s, runlog::EventKind::kSilence, 0, 1.0});
      silent = started ? k - last_fresh_k : k + 1;
      if (live && silent > static_cast<std::uint64_t>(cfg.silence_limit)) {
        supervisor.TripNow(TripReason::kSilent, now_s, static_cast<double>(silent),
                           cfg.silence_limit);
      }
      if (started) {
        // bridge the silence: during a swing the plan plus the last deviation
        // from it, else the linear rig about upright driven by the last command
        if (const State* plan = controller.upcoming()) {
          prediction = *plan + deviation;
        } else {
          prediction = cfg.predict_A * prediction + cfg.predict_B * last_u;
        }
        m = Measurement{};
        m.t_s = now_s;
        m.positions = prediction.head<3>();
        out = controller.Step(m);
        predicted = true;
        ++r.predicted;
      }
    }

    // arming by hand: the links held within the window for the hold time;
    // upright (an operator lifting them), or for a swing-up near the plan's
    // start (hanging) and at rest there
    if (cfg.arm == ArmMode::kAuto && supervisor.state() == SupervisorState::kDisarmed && fresh) {
      const double a1 = out.estimate[1], a2 = out.estimate[1] + out.estimate[2];
      const State* start = tracking ? &cfg.controller.tracking->x.front() : nullptr;
      const double r1 = start ? (*start)[1] : 0.0, r2 = start ? (*start)[1] + (*start)[2] : 0.0;
      if (std::abs(a1 - r1) < cfg.arm_window_rad && std::abs(a2 - r2) < cfg.arm_window_rad) {
        const Eigen::Vector2d angles(a1, a2);
        const bool moved =
            start != nullptr && (angles - rest_from).cwiseAbs().maxCoeff() >= cfg.arm_rest_rad;
        if (within_since < 0.0 || moved) {
          within_since = now_s;  // (a swing-up moving: the wait starts again from here)
          rest_from = angles;
        }
        if (now_s - within_since >= cfg.arm_hold_s - 1e-9) {
          supervisor.Arm();
          r.armed_at_s = now_s;
          push(runlog::EventRecord{k, now_s, runlog::EventKind::kArm});
        }
      } else {
        within_since = -1.0;
      }
    }

    // (while disarmed the swing has not begun: a silent plant's predicted
    // periods step the schedule, but no catch is one)
    if (tracking && !r.caught_at_s && supervisor.state() != SupervisorState::kDisarmed &&
        controller.caught()) {
      r.caught_at_s = now_s;
    }
    // a session's trip cleared once the put-back links pass every check:
    // the last good set in force, then armed as at the start
    if (cfg.rearm && was_tripped && fresh && supervisor.Clear(m, out, now_s)) {
      within_since = -1.0;
      reset_controller = true;
      ++r.tuning.rearms;
    }
    if (cfg.rearm && cfg.arm == ArmMode::kImmediate &&
        supervisor.state() == SupervisorState::kDisarmed && r.tuning.rearms > 0 &&
        !reset_controller) {
      supervisor.Arm();
      push(runlog::EventRecord{k, now_s, runlog::EventKind::kArm});
    }
    double u = started ? supervisor.Update(m, out, now_s) : 0.0;
    // a plan from this period's estimate, every replan_every periods of the swing
    if (planner && started && !controller.caught() &&
        supervisor.state() == SupervisorState::kRunning) {
      const std::int64_t p = controller.period() - 1;  // the period just stepped
      if (p > 0 && p % cfg.replan_every == 0) {
        if (planner->Ask(out.estimate, p)) {
          ++r.replans.asked;
        } else {
          ++r.replans.busy;
        }
      }
    }
    if (stopping || supervisor.tripped()) u = 0.0;
    plant.SetArmed(!stopping && (supervisor.state() == SupervisorState::kArmed ||
                                 supervisor.state() == SupervisorState::kRunning));
    plant.Write(u);
    controller.Applied(u);
    last_u = u;
    const std::int64_t t_done = NowNs();

    // what this period did
    const std::int64_t latency = wake - deadline, compute = t_done - t_read;
    r.latency.Add(latency);
    r.compute.Add(compute);
    ++r.executed;
    const Eigen::Vector3d y =
        m.in_counts ? Eigen::Vector3d((m.positions + cfg.controller.zero_counts).cwiseProduct(res))
                    : Eigen::Vector3d(m.positions);
    if (fresh) {
      r.x_m.Add(y[0]);
      r.th1_rad.Add(y[1]);
      r.th2_rad.Add(y[2]);
    }
    r.u_v.Add(u);
    r.last_estimate = out.estimate;
    const bool overran = t_done > deadline + period_ns;
    if (log || tap) {
      runlog::CycleRecord c;
      c.cycle = k;
      c.t_s = now_s;
      for (int i = 0; i < 3; ++i) c.measured[i] = y[i];
      for (int i = 0; i < 6; ++i) c.estimate[i] = out.estimate[i];
      c.u_controller_v = out.u_v;
      c.u_v = u;
      if (const State* x = plant.true_state()) {
        for (int i = 0; i < 6; ++i) c.true_state[i] = (*x)[i];
        c.flags |= runlog::kCycleTrueState;
      }
      c.latency_us = static_cast<float>(latency * 1e-3);
      c.compute_us = static_cast<float>(compute * 1e-3);
      c.measurement_sequence = plant.measurement_sequence();
      c.supervisor = static_cast<std::uint8_t>(supervisor.state());
      c.trip = static_cast<std::uint8_t>(supervisor.trip().reason);
      c.flags |= (fresh ? runlog::kCycleFresh : 0) | (predicted ? runlog::kCyclePredicted : 0) |
                 (out.saturated ? runlog::kCycleSaturated : 0) |
                 (overran ? runlog::kCycleOverrun : 0);
      if (log) log->Push(c);
      if (tap) tap->Push(c);
    }
    if (supervisor.tripped() && !was_tripped) {
      const Trip& t = supervisor.trip();
      push(runlog::EventRecord{k, now_s, runlog::EventKind::kTrip,
                               static_cast<std::uint16_t>(t.reason), t.value, t.limit});
      ++r.tuning.trips;
      r.tuning.last_trip = t;
      // a trip soon after a change: the change blamed, the last good set next
      if (tuning) {
        if (const std::uint32_t blamed = tuning->Tripped(static_cast<std::int64_t>(k))) {
          log_change(tuning->in_force(), tuning->good(), tuning->in_force().changed, blamed,
                     TuningVerdict::kReverted, TuningReason::kTrip, k, now_s);
          link->reverted.store(blamed, std::memory_order_release);
          ++r.tuning.reverted;
          r.tuning.last_reverted = blamed;
          // the last good set in force from now (the trip stays latched):
          // the next arm runs it, and a session's clearing checks its limits
          tuning->Rearm(static_cast<std::int64_t>(k), controller, supervisor);
          link->in_force.store(tuning->in_force().request, std::memory_order_release);
          r.tuning.in_force = tuning->in_force().request;
        }
      }
      if (cfg.rearm) plant.Lift();
    }
    prev_k = k;
    if (stopping) {
      r.stopped_by = StoppedBy::kSignal;
      break;
    }
    if (supervisor.tripped() && !cfg.rearm) {
      r.stopped_by = StoppedBy::kTrip;
      break;
    }

    // the schedule: the next deadline still ahead (none past the run's end)
    std::uint64_t next = k + 1;
    if (overran) {
      ++r.overruns;
      const auto behind = std::min<std::uint64_t>(
          static_cast<std::uint64_t>((t_done - t0) / period_ns) + 1, periods);
      if (++late_in_a_row >= cfg.max_overruns) {
        supervisor.TripNow(TripReason::kOverrun, now_s, late_in_a_row, cfg.max_overruns);
        plant.SetArmed(false);
        plant.Write(0.0);
        const Trip& t = supervisor.trip();
        push(runlog::EventRecord{k, now_s, runlog::EventKind::kTrip,
                                 static_cast<std::uint16_t>(t.reason), t.value, t.limit});
        r.stopped_by = StoppedBy::kTrip;
        break;
      }
      push(runlog::EventRecord{k, now_s, runlog::EventKind::kOverrun, 0,
                               static_cast<double>(behind - next)});
      r.skipped += behind - next;
      controller.Skip(static_cast<std::int64_t>(behind - next));  // a swing's plan goes on
      next = behind;
    } else {
      late_in_a_row = 0;
    }
    k = next;
  }
  // every period from the start: run, or passed over after an overrun
  r.cycles = r.executed + r.skipped;
  if (tracking) r.tracking_error_max = tracking_error;
  r.trip = supervisor.tripped() || !cfg.rearm ? supervisor.trip() : Trip{};
  if (cfg.rearm && supervisor.tripped() && r.stopped_by == StoppedBy::kDuration) {
    r.stopped_by = StoppedBy::kTrip;
  }
  plant.Disarm(3);
  if (link != nullptr) link->ended.store(true, std::memory_order_release);
  r.packets = plant.packets();
  push(runlog::EventRecord{prev_k, static_cast<double>(prev_k) * ts, runlog::EventKind::kStop,
                           static_cast<std::uint16_t>(r.stopped_by)});
}

}  // namespace cpdip::rt
