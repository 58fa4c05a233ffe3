#include "cpdip/runtime/realtime.hpp"

#include <fmt/format.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <time.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>

namespace cpdip::rt {

std::int64_t NowNs() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

void SleepUntilNs(std::int64_t deadline_ns) noexcept {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(deadline_ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(deadline_ns % 1'000'000'000);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

std::vector<int> AllowedCpus() {
  cpu_set_t set;
  CPU_ZERO(&set);
  std::vector<int> cpus;
  if (sched_getaffinity(0, sizeof(set), &set) != 0) return cpus;
  for (int c = 0; c < CPU_SETSIZE; ++c) {
    if (CPU_ISSET(c, &set)) cpus.push_back(c);
  }
  return cpus;
}

int StartOrdinaryThread(pthread_t& thread, const std::vector<int>& cpus, void* (*run)(void*),
                        void* arg) noexcept {
  pthread_attr_t attr;
  pthread_attr_init(&attr);
  pthread_attr_setinheritsched(&attr, PTHREAD_EXPLICIT_SCHED);
  pthread_attr_setschedpolicy(&attr, SCHED_OTHER);
  sched_param none{};
  pthread_attr_setschedparam(&attr, &none);
  if (!cpus.empty()) {
    cpu_set_t set;
    CPU_ZERO(&set);
    for (int c : cpus) CPU_SET(c, &set);
    pthread_attr_setaffinity_np(&attr, sizeof(set), &set);
  }
  const int e = pthread_create(&thread, &attr, run, arg);
  pthread_attr_destroy(&attr);
  return e;
}

namespace {
// touches a stack region now so that the loop never page-faults on it
[[gnu::noinline]] void PrefaultStack() {
  volatile unsigned char stack[256 * 1024];
  for (std::size_t i = 0; i < sizeof(stack); i += 4096) stack[i] = 0;
}
}  // namespace

RealtimeStatus ApplyRealtime(const RealtimeRequest& r) {
  RealtimeStatus s;
  if (r.lock_memory) {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
      s.memory_locked = true;
      PrefaultStack();
    } else {
      s.notes.push_back(
          fmt::format("memory not locked: mlockall: {} (raise `ulimit -l` or grant CAP_IPC_LOCK)",
                      std::strerror(errno)));
    }
  }
  const std::vector<int> cpus = AllowedCpus();
  int cpu = r.cpu;
  if (cpu == -1 && !cpus.empty()) cpu = cpus.back();
  if (cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(cpu, &set);
    const int e = pthread_setaffinity_np(pthread_self(), sizeof(set), &set);
    if (e == 0) {
      s.cpu = cpu;
    } else {
      s.notes.push_back(fmt::format("not pinned to cpu {}: {}", cpu, std::strerror(e)));
    }
  }
  if (r.fifo_priority > 0) {
    sched_param p{};
    p.sched_priority = std::clamp(r.fifo_priority, sched_get_priority_min(SCHED_FIFO),
                                  sched_get_priority_max(SCHED_FIFO));
    const int e = pthread_setschedparam(pthread_self(), SCHED_FIFO, &p);
    if (e == 0) {
      s.sched_fifo = true;
      s.priority = p.sched_priority;
    } else {
      s.notes.push_back(fmt::format(
          "not SCHED_FIFO: {} (run as root, grant CAP_SYS_NICE, or set an rtprio limit in "
          "/etc/security/limits.conf); the loop runs SCHED_OTHER",
          std::strerror(e)));
    }
  }
  return s;
}

Histogram::Histogram() : bins_(kFine + kCoarse + 1, 0) {}

std::int64_t Histogram::UpperEdge(int bin) noexcept {
  if (bin < kFine) return static_cast<std::int64_t>(bin + 1) * 100;
  if (bin < kFine + kCoarse) return 2'000'000 + static_cast<std::int64_t>(bin - kFine + 1) * 10'000;
  return INT64_MAX;
}

void Histogram::Add(std::int64_t ns) noexcept {
  if (ns < 0) ns = 0;
  int bin;
  if (ns < 2'000'000) {
    bin = static_cast<int>(ns / 100);
  } else if (ns < 200'000'000) {
    bin = kFine + static_cast<int>((ns - 2'000'000) / 10'000);
  } else {
    bin = kFine + kCoarse;
  }
  ++bins_[static_cast<std::size_t>(bin)];
  ++count_;
  max_ns_ = std::max(max_ns_, ns);
}

std::int64_t Histogram::QuantileNs(double q) const noexcept {
  if (count_ == 0) return 0;
  const auto rank = static_cast<std::uint64_t>(std::ceil(std::clamp(q, 0.0, 1.0) * count_));
  std::uint64_t seen = 0;
  for (std::size_t b = 0; b < bins_.size(); ++b) {
    seen += bins_[b];
    if (seen >= std::max<std::uint64_t>(rank, 1)) {
      return std::min(UpperEdge(static_cast<int>(b)), max_ns_);
    }
  }
  return max_ns_;
}

std::vector<std::pair<std::int64_t, std::uint64_t>> Histogram::Summary() const {
  std::vector<std::pair<std::int64_t, std::uint64_t>> out;
  if (count_ == 0) return out;
  // rows at 1, 2, 5, 10, 20, 50 ... us over the binned range (to 200 ms)
  constexpr int kBinned = kFine + kCoarse;
  std::int64_t decade = 1000;
  int step = 0;
  int b = 0;
  while (b < kBinned) {
    const std::int64_t edge = decade * (step == 0 ? 1 : step == 1 ? 2 : 5);
    std::uint64_t acc = 0;
    while (b < kBinned && UpperEdge(b) <= edge) acc += bins_[static_cast<std::size_t>(b++)];
    if (acc > 0) out.emplace_back(edge, acc);
    if (++step == 3) {
      step = 0;
      decade *= 10;  // the last row's edge, 500 ms, is past the binned range
    }
  }
  // the overflow bin (200 ms and over) as one row up to the largest value
  if (const std::uint64_t over = bins_[static_cast<std::size_t>(kBinned)]; over > 0) {
    out.emplace_back(max_ns_, over);
  }
  return out;
}

}  // namespace cpdip::rt
