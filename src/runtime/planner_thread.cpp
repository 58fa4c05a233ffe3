#include "cpdip/runtime/planner_thread.hpp"

#include <fmt/format.h>

#include <cstring>
#include <utility>

#include "cpdip/core/error.hpp"
#include "cpdip/runtime/realtime.hpp"

namespace cpdip::rt {

PlannerThread::PlannerThread(std::shared_ptr<ScheduleSource> source, std::int64_t latency,
                             const std::vector<int>& cpus)
    : source_(std::move(source)), latency_(latency) {
  if (!source_) throw InputError("replanning: no planner given");
  if (latency_ < 1) {
    throw InputError(fmt::format("replanning: latency {} periods: expected at least 1", latency_));
  }
  if (const int e = StartOrdinaryThread(thread_, cpus, &PlannerThread::Main, this); e != 0) {
    throw InputError(fmt::format("replanning: cannot start the planner: {}", std::strerror(e)));
  }
}

PlannerThread::~PlannerThread() {
  phase_.store(kStop, std::memory_order_release);
  phase_.notify_one();
  pthread_join(thread_, nullptr);
}

void* PlannerThread::Main(void* self) noexcept {
  static_cast<PlannerThread*>(self)->Run();
  return nullptr;
}

bool PlannerThread::Ask(const State& estimate, std::int64_t k) noexcept {
  if (in_flight_ || phase_.load(std::memory_order_acquire) != kIdle) return false;
  estimate_ = estimate;
  k_ = k;
  origin_ = k + latency_;
  in_flight_ = true;
  phase_.store(kAsked, std::memory_order_release);
  phase_.notify_one();
  return true;
}

PlannerThread::Outcome PlannerThread::Poll(Controller& controller) noexcept {
  if (!in_flight_ || controller.period() < origin_) return Outcome::kNone;
  in_flight_ = false;
  int expected = kAsked;
  if (phase_.compare_exchange_strong(expected, kDropping, std::memory_order_acq_rel)) {
    return Outcome::kLate;  // the planner drops the answer when it comes
  }
  // done: the answer is the loop's until idle is stored
  Outcome outcome = Outcome::kNoPlan;
  if (answer_) {
    std::shared_ptr<const TrackingSchedule> replaced = controller.SwitchSchedule(answer_, origin_);
    if (replaced) {
      retired_ = std::move(replaced);
      feedback_ = Feedback::kSwitched;
      outcome = Outcome::kSwitched;
    } else {
      retired_ = std::move(answer_);
      feedback_ = Feedback::kRefused;
      outcome = Outcome::kRefused;
    }
  }
  phase_.store(kIdle, std::memory_order_release);
  return outcome;
}

void PlannerThread::Acknowledge() noexcept {
  if (feedback_ != Feedback::kNone) {
    try {
      source_->Switched(feedback_ == Feedback::kSwitched);
    } catch (...) {
      // the source's bookkeeping failed: its next plan starts cold
    }
    feedback_ = Feedback::kNone;
  }
  retired_.reset();
}

void PlannerThread::Run() noexcept {
  for (;;) {
    int p = phase_.load(std::memory_order_acquire);
    while (p == kIdle || p == kDone) {
      phase_.wait(p, std::memory_order_acquire);
      p = phase_.load(std::memory_order_acquire);
    }
    // the loop's word on the last answer (at a stop too: the last switch)
    Acknowledge();
    if (p == kStop) break;
    // asked (kDropping is only ever set by the loop from asked, below)
    std::shared_ptr<const TrackingSchedule> plan;
    try {
      plan = source_->Plan(estimate_, k_, latency_);
    } catch (...) {
      plan.reset();  // no plan: the schedule in use goes on
    }
    answer_ = plan;
    int expected = kAsked;
    if (phase_.compare_exchange_strong(expected, kDone, std::memory_order_acq_rel)) continue;
    // too late (or stopping): the answer is dropped here, off the loop
    answer_.reset();
    if (plan) {
      feedback_ = Feedback::kRefused;  // (not switched to)
      Acknowledge();
    }
    plan.reset();
    if (expected == kStop) break;
    expected = kDropping;  // (not over a stop that came meanwhile)
    if (!phase_.compare_exchange_strong(expected, kIdle, std::memory_order_acq_rel)) break;
  }
  answer_.reset();
  retired_.reset();
}

}  // namespace cpdip::rt
