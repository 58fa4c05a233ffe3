#pragma once
/// @file
/// What a real-time loop needs from Linux: the monotonic clock, absolute
/// deadlines (clock_nanosleep with TIMER_ABSTIME, so that the schedule never
/// drifts by the time a period took), locked and pre-faulted memory,
/// SCHED_FIFO and a pinned core; and a histogram of latencies that records
/// without allocating. docs/realtime.md says how to set up the machine.

#include <pthread.h>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace cpdip::rt {

/// CLOCK_MONOTONIC, ns.
std::int64_t NowNs() noexcept;
/// Sleeps until CLOCK_MONOTONIC reads `deadline_ns` (absolute; EINTR resumed).
void SleepUntilNs(std::int64_t deadline_ns) noexcept;

/// What to ask of the machine. Each is tried; what is refused is said in
/// RealtimeStatus, never an error (a loop still runs, less deterministic).
struct RealtimeRequest {
  bool lock_memory = true;  ///< mlockall(MCL_CURRENT | MCL_FUTURE) and a pre-faulted stack
  int fifo_priority = 80;   ///< SCHED_FIFO at this priority (1..99); 0: stay SCHED_OTHER
  int cpu = -1;             ///< pin the calling thread here; -1: the last allowed core; -2: none
};

struct RealtimeStatus {
  bool sched_fifo = false;
  int priority = 0;
  bool memory_locked = false;
  int cpu = -1;                    ///< the core the thread is pinned to; -1: not pinned
  std::vector<std::string> notes;  ///< what was refused and why, in plain words
};

/// Applies `request` to the calling thread (and, for memory, the process).
RealtimeStatus ApplyRealtime(const RealtimeRequest& request);
/// The cores this process may run on, in order.
std::vector<int> AllowedCpus();
/// Starts `run(arg)` on a new thread that is ordinary from its first
/// instruction: SCHED_OTHER, on `cpus` (empty: where the process may run),
/// whatever the calling thread's policy and core (the loop's, perhaps). The
/// log's writer and the swing-up's planner run so. 0, or pthread_create's
/// error number.
int StartOrdinaryThread(pthread_t& thread, const std::vector<int>& cpus, void* (*run)(void*),
                        void* arg) noexcept;

/// The smallest and largest of a series.
struct Range {
  double min = 0.0, max = 0.0;
  bool any = false;
  void Add(double v) noexcept {
    if (!any) {
      min = max = v;
      any = true;
    } else {
      min = v < min ? v : min;
      max = v > max ? v : max;
    }
  }
};

/// A latency histogram, ns: 100 ns bins up to 2 ms, 10 us bins up to 200 ms,
/// one overflow bin; the largest value exactly. Add() never allocates.
class Histogram {
 public:
  Histogram();
  void Add(std::int64_t ns) noexcept;
  std::uint64_t count() const noexcept { return count_; }
  std::int64_t max_ns() const noexcept { return max_ns_; }
  /// The q-quantile (0..1), as the upper edge of its bin, capped at the
  /// largest value; 0 when empty.
  std::int64_t QuantileNs(double q) const noexcept;
  /// The counts merged into rows with upper edges 1, 2, 5, 10, 20, 50 ... us,
  /// as {upper edge ns, count}; empty rows left out.
  std::vector<std::pair<std::int64_t, std::uint64_t>> Summary() const;

 private:
  static constexpr int kFine = 20000;    // 100 ns x 20000 = 2 ms
  static constexpr int kCoarse = 19800;  // 10 us bins from 2 ms to 200 ms
  std::vector<std::uint64_t> bins_;
  std::uint64_t count_ = 0;
  std::int64_t max_ns_ = 0;
  static std::int64_t UpperEdge(int bin) noexcept;
};

}  // namespace cpdip::rt
