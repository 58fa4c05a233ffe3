// The real-time runtime: the protocol's and the log's framing against their
// published check values, the faults of issue 11 on loopback (a lossy link, a
// killed plant, a killed runner, SIGKILL and SIGTERM mid-run, garbage and
// replays), and `cpdip run` against `cpdip simulate` of the same scenario.
//
// The process tests run real time on loopback (127.0.0.1 only), each bounded
// by its --duration and a wait limit; CTest runs them one at a time
// (RESOURCE_LOCK realtime) so that two loops never share a core.

#include <fcntl.h>
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <pty.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <termios.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <mutex>
#include <new>
#include <numbers>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "cpdip/core/units.hpp"
#include "cpdip/docs/run.hpp"
#include "cpdip/docs/run_record.hpp"
#include "cpdip/loop/period.hpp"
#include "cpdip/model/euler_lagrange.hpp"
#include "cpdip/paper/presets.hpp"
#include "cpdip/plant/simulated_plant.hpp"
#include "cpdip/runtime/log.hpp"
#include "cpdip/runtime/planner_thread.hpp"
#include "cpdip/runtime/plant_faults.hpp"
#include "cpdip/runtime/plant_server.hpp"
#include "cpdip/runtime/protocol.hpp"
#include "cpdip/runtime/realtime.hpp"
#include "cpdip/runtime/runner.hpp"
#include "cpdip/runtime/udp.hpp"
#include "cpdip/sim/simulator.hpp"
#include "cpdip/swingup/setup.hpp"

extern char** environ;

// allocations made on a thread while it counts them (the loop's promise).
// GCC cannot see that the replaced new and delete pair malloc with free.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif
namespace {
thread_local bool t_counting = false;
thread_local long t_allocations = 0;
}  // namespace
void* operator new(std::size_t n) {
  if (t_counting) ++t_allocations;
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace cpdip {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

std::span<const std::uint8_t> Bytes(const char* s) {
  return {reinterpret_cast<const std::uint8_t*>(s), std::strlen(s)};
}

// ---------------------------------------------------------------- checksums

TEST(Crc, PublishedCheckValues) {
  // the "check" values of the CRC catalogue (Greg Cook's reveng) for "123456789"
  EXPECT_EQ(protocol::Crc32(Bytes("123456789")), 0xCBF43926u);
  EXPECT_EQ(runlog::Crc32c(Bytes("123456789")), 0xE3069283u);
}

// ---------------------------------------------------------------- datagrams

protocol::MeasurementDatagram SomeMeasurement() {
  protocol::MeasurementDatagram m;
  m.sequence = 0xDEADBEEF;
  m.status = protocol::kStatusHealthy | protocol::kStatusArmed;
  m.plant_time_ns = 0x0123456789ABCDEFull;
  m.counts = {-123456, 7, 2147483647};
  m.command_sequence = 42;
  m.applied_v = -9.5f;
  return m;
}

TEST(Protocol, RoundTripsAndTheLayoutIsLittleEndian) {
  std::array<std::uint8_t, protocol::kMeasurementSize> b;
  protocol::Encode(SomeMeasurement(), b);
  // the bytes docs/protocol.md specifies: "CPDP", version 1, type 1, size 48
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(b.data()), 4), "CPDP");
  EXPECT_EQ(b[4], 1);
  EXPECT_EQ(b[5], 1);
  EXPECT_EQ(b[6], 48);
  EXPECT_EQ(b[7], 0);
  EXPECT_EQ(b[8], 0xEF);  // sequence 0xDEADBEEF, low byte first
  EXPECT_EQ(b[11], 0xDE);
  // the trailing CRC is CRC-32 of the 44 bytes before it, little-endian
  const std::uint32_t crc = protocol::Crc32({b.data(), 44});
  EXPECT_EQ(b[44] | (b[45] << 8) | (b[46] << 16) | (static_cast<std::uint32_t>(b[47]) << 24), crc);
  protocol::MeasurementDatagram d;
  ASSERT_EQ(protocol::Decode(b, d), protocol::DecodeError::kNone);
  EXPECT_EQ(d.sequence, 0xDEADBEEFu);
  EXPECT_EQ(d.plant_time_ns, 0x0123456789ABCDEFull);
  EXPECT_EQ(d.counts[0], -123456);
  EXPECT_EQ(d.counts[2], 2147483647);
  EXPECT_EQ(d.applied_v, -9.5f);

  protocol::CommandDatagram c{7, protocol::kFlagArm, 99, 3.25f}, e;
  std::array<std::uint8_t, protocol::kCommandSize> cb;
  protocol::Encode(c, cb);
  ASSERT_EQ(protocol::Decode(cb, e), protocol::DecodeError::kNone);
  EXPECT_EQ(e.sequence, 7u);
  EXPECT_EQ(e.flags, protocol::kFlagArm);
  EXPECT_EQ(e.command_v, 3.25f);
}

TEST(Protocol, EverySingleBitErrorAndEveryTruncationIsRejected) {
  std::array<std::uint8_t, protocol::kMeasurementSize> b;
  protocol::Encode(SomeMeasurement(), b);
  protocol::MeasurementDatagram d;
  // a CRC detects every single-bit error; the header checks come first
  for (std::size_t bit = 0; bit < 8 * b.size(); ++bit) {
    auto f = b;
    f[bit / 8] ^= static_cast<std::uint8_t>(1u << (bit % 8));
    EXPECT_NE(protocol::Decode(f, d), protocol::DecodeError::kNone) << "bit " << bit;
  }
  for (std::size_t n = 0; n < b.size(); ++n) {
    EXPECT_EQ(protocol::Decode({b.data(), n}, d), protocol::DecodeError::kSize) << n;
  }
  // a command is not a measurement
  std::array<std::uint8_t, protocol::kCommandSize> cb;
  protocol::Encode(protocol::CommandDatagram{}, cb);
  EXPECT_EQ(protocol::Decode(cb, d), protocol::DecodeError::kSize);
  auto v = b;
  v[4] = 2;  // another version
  EXPECT_EQ(protocol::Decode(v, d), protocol::DecodeError::kVersion);
}

TEST(Protocol, TheSequenceWindowTellsNewLateAndReplayed) {
  using V = protocol::SequenceWindow::Verdict;
  protocol::SequenceWindow w;
  EXPECT_EQ(w.Accept(10), V::kNewest);
  EXPECT_EQ(w.Accept(12), V::kNewest);
  EXPECT_EQ(w.Accept(11), V::kLate);       // reordered
  EXPECT_EQ(w.Accept(11), V::kDuplicate);  // and replayed
  EXPECT_EQ(w.Accept(12), V::kDuplicate);
  EXPECT_EQ(w.Accept(200), V::kNewest);
  EXPECT_EQ(w.Accept(136), V::kTooOld);  // 64 behind
  EXPECT_EQ(w.Accept(137), V::kLate);
  EXPECT_EQ(w.span(), 191u);  // 10 .. 200
  // serial arithmetic across the 32-bit wrap
  protocol::SequenceWindow wrap;
  EXPECT_EQ(wrap.Accept(0xFFFFFFFE), V::kNewest);
  EXPECT_EQ(wrap.Accept(1), V::kNewest);
  EXPECT_EQ(wrap.Accept(0xFFFFFFFF), V::kLate);
  EXPECT_EQ(wrap.span(), 4u);
}

// ---------------------------------------------------------------- the log

fs::path Temp(const std::string& name) {
  return fs::temp_directory_path() / (name + "_" + std::to_string(::getpid()));
}

std::vector<std::uint8_t> ReadBytes(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

TEST(RuntimeLog, RecordsReadBackAndEveryTruncationKeepsTheWholeOnes) {
  const fs::path path = Temp("cpdip_log_unit");
  {
    runlog::Writer w(path, R"({"program":"test"})");
    for (std::uint64_t k = 0; k < 50; ++k) {
      runlog::CycleRecord c;
      c.cycle = k;
      c.t_s = 1e-3 * static_cast<double>(k);
      c.u_v = -0.5 * static_cast<double>(k);
      c.estimate[5] = 1.0 / (1.0 + static_cast<double>(k));
      w.Push(c);
    }
    w.Push(runlog::EventRecord{49, 0.049, runlog::EventKind::kStop, 1, 0.0, 0.0});
    w.Close();
    EXPECT_EQ(w.stats().records, 52u);
    EXPECT_EQ(w.stats().dropped, 0u);
  }
  const std::vector<std::uint8_t> bytes = ReadBytes(path);
  const runlog::Scan s = runlog::ScanBytes(bytes);
  ASSERT_FALSE(s.first_damaged_byte.has_value()) << s.damage;
  EXPECT_EQ(s.header_json, R"({"program":"test"})");
  ASSERT_EQ(s.cycles.size(), 50u);
  EXPECT_EQ(s.cycles[49].u_v, -24.5);
  EXPECT_EQ(s.cycles[7].estimate[5], 1.0 / 8.0);
  EXPECT_EQ(s.events.size(), 1u);
  EXPECT_TRUE(s.sequence_gaps.empty());
  // the file cut at every byte of its last two records: what is whole stays,
  // and the rest is a torn tail that starts where the last whole record ends
  const std::size_t record = runlog::kFrameBytes + runlog::kCyclePayload;
  const std::size_t event = runlog::kFrameBytes + runlog::kEventPayload;
  for (std::size_t cut = bytes.size() - event - record; cut < bytes.size(); ++cut) {
    const runlog::Scan t = runlog::ScanBytes({bytes.data(), cut});
    const std::size_t whole_end =
        cut >= bytes.size() - event ? bytes.size() - event : bytes.size() - event - record;
    EXPECT_EQ(t.valid_bytes, whole_end) << cut;
    EXPECT_EQ(t.torn_tail, cut != whole_end) << cut;
    EXPECT_EQ(t.first_damaged_byte.has_value(), cut != whole_end) << cut;
  }
  // a flipped byte inside record 10 is damage there, not a torn tail
  auto damaged = bytes;
  const std::size_t header = s.valid_bytes - 50 * record - event;
  damaged[header + 10 * record + 40] ^= 0x10;
  const runlog::Scan d = runlog::ScanBytes(damaged);
  ASSERT_TRUE(d.first_damaged_byte.has_value());
  EXPECT_EQ(*d.first_damaged_byte, header + 10 * record);
  EXPECT_FALSE(d.torn_tail);
  EXPECT_EQ(d.cycles.size(), 10u);
  fs::remove(path);
}

TEST(RuntimeLog, AFullRingRefusesInsteadOfWaiting) {
  runlog::Ring ring(4);
  runlog::Ring::Item item;
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(ring.Push(item));
  EXPECT_FALSE(ring.Push(item));  // full: the caller counts a dropout
  EXPECT_TRUE(ring.Pop(item));
  EXPECT_TRUE(ring.Push(item));
  EXPECT_THROW(runlog::Ring(3), InputError);
}

// ---------------------------------------------------------------- the histogram

TEST(Histogram, QuantilesAgreeWithTheSortedSampleWithinABin) {
  std::mt19937_64 gen(7);
  std::lognormal_distribution<double> dist(10.0, 1.0);  // around 22 us, a long tail
  std::vector<std::int64_t> v;
  rt::Histogram h;
  for (int i = 0; i < 20000; ++i) {
    const auto ns = static_cast<std::int64_t>(dist(gen));
    v.push_back(ns);
    h.Add(ns);
  }
  std::sort(v.begin(), v.end());
  for (const double q : {0.5, 0.9, 0.99, 0.999}) {
    const std::int64_t exact = v[static_cast<std::size_t>(std::ceil(q * v.size())) - 1];
    const std::int64_t bin = exact < 2'000'000 ? 100 : 10'000;  // the bin widths
    EXPECT_GE(h.QuantileNs(q), exact) << q;
    EXPECT_LE(h.QuantileNs(q), exact + bin) << q;
  }
  EXPECT_EQ(h.max_ns(), v.back());
  // every sample is in one row of the summary, a 250 ms one (past the bins) too
  h.Add(250'000'000);
  h.Add(3'000'000);
  std::uint64_t total = 0;
  std::int64_t last_edge = 0;
  for (const auto& [edge, count] : h.Summary()) {
    EXPECT_GT(edge, last_edge);
    last_edge = edge;
    total += count;
  }
  EXPECT_EQ(total, v.size() + 2);
  EXPECT_EQ(last_edge, 250'000'000);
  EXPECT_EQ(h.QuantileNs(1.0), 250'000'000);
}

// ---------------------------------------------------------------- the prediction

TEST(Runner, ThePredictionMatchesTheNonlinearRigOverOnePeriod) {
  // Ad x + Bd u against the simulated rig's own RK4 over 1 ms from a small
  // state: they differ by the linearisation's error, second order in the
  // state (|x| ~ 1e-3 gives ~1e-6 relative to the step), far below the change
  const Rig rig = DefaultRig();
  rt::RunnerConfig cfg;
  rt::SetPrediction(cfg, rig);
  SimulatedPlantParams p;
  p.rig = rig;
  p.substeps = 50;
  State x0;
  x0 << 0.001, 0.002, -0.0015, 0.01, -0.02, 0.03;
  SimulatedPlant plant(p, x0);
  const double u = 1.5;
  plant.Write(u);
  plant.Advance(1e-3);
  const State predicted = cfg.predict_A * x0 + cfg.predict_B * u;
  const double change = (plant.state() - x0).norm();
  EXPECT_LT((predicted - plant.state()).norm(), 1e-3 * change);
}

// ---------------------------------------------------------------- the loop, in process

rt::RunnerConfig Fig6Runner(double duration_s) {
  const SimulationConfig c = Preset("fig6");
  rt::RunnerConfig cfg;
  cfg.controller = EffectiveControllerParams(c);
  cfg.limits = EffectiveSupervisorLimits(c);
  cfg.duration_s = duration_s;
  rt::SetPrediction(cfg, c.rig);
  return cfg;
}

TEST(Runner, ALoopPeriodAllocatesNothingOnTheLoopsThread) {
  const SimulationConfig c = Preset("fig6");
  rt::RunnerConfig cfg = Fig6Runner(0.3);
  cfg.max_overruns = std::numeric_limits<int>::max();  // a loaded machine's stalls: no trip
  rt::SimulatedLoopPlant plant(EffectivePlantParams(c), c.x0);
  const fs::path path = Temp("cpdip_rt_alloc.log");
  runlog::Writer log(path, "{}");
  rt::RunnerResult r;
  t_allocations = 0;
  t_counting = true;
  rt::RunLoop(cfg, plant, &log, nullptr, r);
  t_counting = false;
  log.Close();
  EXPECT_EQ(t_allocations, 0);
  EXPECT_EQ(r.executed + r.skipped, 300u);
  EXPECT_EQ(log.stats().records, 1 + r.executed + 2 + r.overruns);  // header, cycles, arm, stop
  fs::remove(path);
}

// ---------------------------------------------------------------- replanning in real time

// A schedule that holds the rig upright (x_plan = 0, u_plan = 0, the
// stationary gain), `samples` long: what the replanning mechanism is tested
// on, without IPOPT (swingup/ tests the plans themselves).
std::shared_ptr<const TrackingSchedule> UprightSchedule(const Gain& K, int samples) {
  auto s = std::make_shared<TrackingSchedule>();
  s->x.assign(static_cast<std::size_t>(samples) + 1, State::Zero());
  s->u.assign(static_cast<std::size_t>(samples), 0.0);
  s->K.assign(static_cast<std::size_t>(samples), K);
  return s;
}

// The loop's periods as they pass (the tap runs on the loop's thread, once a
// period): how far the loop got, for a planner to watch; and, from the first
// period on, the loop thread's allocations counted.
class PeriodCounter final : public rt::CycleTap {
 public:
  void Push(const runlog::CycleRecord& c) noexcept override {
    t_counting = true;
    cycle.store(c.cycle, std::memory_order_release);
  }
  std::atomic<std::uint64_t> cycle{0};
};

// A planner whose every schedule ends in period `end` (so that the period
// the swing-up is caught in tells which schedule was in use); the first
// plan, with `slow`, returns only once the loop has run `slow_periods`
// periods past the period the plan was due in (at most 10 s).
class TestSource final : public ScheduleSource {
 public:
  TestSource(Gain K, std::int64_t end, const PeriodCounter& counter, std::int64_t slow_periods)
      : K_(K), end_(end), counter_(counter), slow_periods_(slow_periods) {}
  std::shared_ptr<const TrackingSchedule> Plan(const State& estimate, std::int64_t k,
                                               std::int64_t latency) override {
    asked.push_back({k, estimate});
    if (slow_periods_ > 0 && asked.size() == 1) {
      slow_from = counter_.cycle.load(std::memory_order_acquire);
      const auto until = std::chrono::steady_clock::now() + 10s;
      while (counter_.cycle.load(std::memory_order_acquire) <
                 static_cast<std::uint64_t>(k + latency + slow_periods_) &&
             std::chrono::steady_clock::now() < until) {
        std::this_thread::sleep_for(1ms);
      }
      slow_to = counter_.cycle.load(std::memory_order_acquire);
    }
    return UprightSchedule(K_, static_cast<int>(end_ - (k + latency)));
  }
  void Switched(bool switched) override { feedback.push_back(switched); }

  std::vector<std::pair<std::int64_t, State>> asked;
  std::vector<bool> feedback;
  std::uint64_t slow_from = 0, slow_to = 0;

 private:
  Gain K_;
  std::int64_t end_;
  const PeriodCounter& counter_;
  std::int64_t slow_periods_;
};

struct Replanned {
  rt::RunnerResult result;
  runlog::Scan scan;
  long allocations = 0;
};

// fig6's controller tracking a 3 s upright schedule for 1.5 s, replanned
// every 200 periods with a latency of 150, each plan ending in period 1000
Replanned RunReplanned(const std::shared_ptr<TestSource>& source, PeriodCounter& counter) {
  const SimulationConfig c = Preset("fig6");
  rt::RunnerConfig cfg = Fig6Runner(1.5);
  cfg.max_overruns = std::numeric_limits<int>::max();  // a loaded machine's stalls: no trip
  cfg.controller.tracking = UprightSchedule(cfg.controller.K, 3000);
  cfg.replanner = source;
  cfg.replan_every = 200;
  cfg.replan_latency = 150;
  rt::SimulatedLoopPlant plant(EffectivePlantParams(c), c.x0);
  const fs::path path = Temp("cpdip_rt_replan.log");
  Replanned out;
  {
    runlog::Writer log(path, "{}");
    t_allocations = 0;
    rt::RunLoop(cfg, plant, &log, nullptr, out.result, &counter);
    t_counting = false;
    out.allocations = t_allocations;
    log.Close();
  }
  out.scan = runlog::ScanFile(path);
  fs::remove(path);
  return out;
}

TEST(Runner, AReplannedScheduleIsSwitchedInItsPeriodWithoutAnAllocation) {
  PeriodCounter counter;
  const Gain K = Fig6Runner(1.0).controller.K;
  auto source = std::make_shared<TestSource>(K, 1000, counter, 0);
  const Replanned r = RunReplanned(source, counter);
  const rt::RunnerResult::Replans& p = r.result.replans;
  // from the first period on, the loop's thread allocated nothing, across
  // every switch (the schedules replaced are freed on the planner's thread)
  EXPECT_EQ(r.allocations, 0);
  // asked after periods 200, 400, 600, 800 (the swing caught at 1000 asks
  // no more), less any a stall passed over; each due 150 periods later
  ASSERT_FALSE(source->asked.empty());
  EXPECT_EQ(p.asked, source->asked.size());
  EXPECT_LE(p.asked, 4u);
  EXPECT_EQ(p.busy, 0u);
  EXPECT_EQ(p.switched + p.late + p.refused + p.no_plan, p.asked);
  for (const auto& [k, estimate] : source->asked) {
    EXPECT_EQ(k % 200, 0) << k;
    // from the estimate of that period: the log's cycle k (an immediate arm:
    // the loop's period is the controller's)
    const auto it = std::find_if(r.scan.cycles.begin(), r.scan.cycles.end(),
                                 [k = k](const auto& c) { return c.cycle == std::uint64_t(k); });
    ASSERT_NE(it, r.scan.cycles.end()) << k;
    for (int i = 0; i < 6; ++i) EXPECT_EQ(estimate[i], it->estimate[i]) << k;
  }
  // switched in the period k + latency (or, when a stall passed that one
  // over, in the first period run after it), and the planner told so
  int events = 0;
  for (const auto& e : r.scan.events) {
    if (e.kind != runlog::EventKind::kReplan) continue;
    ++events;
    EXPECT_EQ(static_cast<std::int64_t>(e.value) % 200, 150);
    if (e.reason == static_cast<std::uint16_t>(rt::PlannerThread::Outcome::kSwitched)) {
      const auto due = static_cast<std::uint64_t>(e.value);
      EXPECT_GE(e.cycle, due);
      for (const auto& c : r.scan.cycles) {
        EXPECT_FALSE(c.cycle >= due && c.cycle < e.cycle) << "period " << c.cycle << " ran";
      }
    }
  }
  EXPECT_EQ(events, static_cast<int>(p.asked));
  ASSERT_EQ(p.switched_at.size(), p.switched);
  for (const std::int64_t at : p.switched_at) EXPECT_EQ(at % 200, 150);
  EXPECT_EQ(std::count(source->feedback.begin(), source->feedback.end(), true),
            static_cast<long>(p.switched));
  // a plan 150 ms in a thread of its own that does nothing but return: at
  // least one of them in time on any machine that runs the loop at all.
  // The schedule in use is the replanned one: caught at its end, period
  // 1000, not at 3000 as the first schedule would be
  ASSERT_GE(p.switched, 1u);
  ASSERT_TRUE(r.result.caught_at_s.has_value());
  EXPECT_NEAR(*r.result.caught_at_s, 1.0, 1.5e-3);
  EXPECT_EQ(r.result.stopped_by, rt::StoppedBy::kDuration);
}

TEST(Runner, ASlowReplanNeverDelaysAPeriodAndIsDroppedWhenLate) {
  PeriodCounter counter;
  const Gain K = Fig6Runner(1.0).controller.K;
  // the first plan (asked after period k = 200, due in k + 150) returns
  // only once the loop has reached period k + 170: the loop cannot be
  // waiting for it. (k is 400 or later when a stall on a loaded machine
  // passed period 200 over: its ask with it)
  auto source = std::make_shared<TestSource>(K, 1000, counter, 20);
  const Replanned r = RunReplanned(source, counter);
  const rt::RunnerResult::Replans& p = r.result.replans;
  ASSERT_GE(source->asked.size(), 1u);
  const std::int64_t k = source->asked.front().first;
  EXPECT_EQ(k % 200, 0) << k;
  // while it ran, the loop went on past its period (the wait ended on the
  // loop's progress, not on the 10 s limit)
  EXPECT_GE(source->slow_to, static_cast<std::uint64_t>(k + 170));
  EXPECT_GE(source->slow_to - source->slow_from, 150u);
  // every period of the run was run or passed over after an overrun (the
  // runner's own count), none missing for the planner
  EXPECT_EQ(r.result.cycles, 1500u);
  // not switched to in period k + 150: late, and the planner told so
  ASSERT_FALSE(source->feedback.empty());
  EXPECT_FALSE(source->feedback.front());
  EXPECT_GE(p.late, 1u);
  bool late_due = false;
  for (const auto& e : r.scan.events) {
    if (e.kind == runlog::EventKind::kReplan && e.value == static_cast<double>(k + 150)) {
      late_due = e.reason == static_cast<std::uint16_t>(rt::PlannerThread::Outcome::kLate);
    }
  }
  EXPECT_TRUE(late_due) << k + 150;
  for (const std::int64_t at : p.switched_at) EXPECT_NE(at, k + 150);
  EXPECT_EQ(r.allocations, 0);
  EXPECT_EQ(r.result.stopped_by, rt::StoppedBy::kDuration);
}

// a plant whose read takes 1.6 ms: every period ends after the next deadline
class SlowPlant final : public rt::LoopPlant {
 public:
  Measurement Read() noexcept override {
    const std::int64_t until = rt::NowNs() + 1'600'000;
    while (rt::NowNs() < until) {
    }
    Measurement m;
    m.t_s = 0.0;
    return m;
  }
  void Write(double) noexcept override {}
};

// ---------------------------------------------------------------- tuning in real time

// fig6's run with a tuner (its token "t"), and a helper thread that, once the
// loop has passed period `at`, proposes `set` as the page would
struct TunedRun {
  rt::RunnerResult result;
  runlog::Scan scan;
  long allocations = 0;
  rt::Tuner::SetResult answer;
  std::shared_ptr<rt::Tuner> tuner;
};
TunedRun RunTuned(double duration_s, std::uint64_t at, std::vector<ParameterAssignment> set,
                  bool rearm) {
  const SimulationConfig c = Preset("fig6");
  rt::RunnerConfig cfg = Fig6Runner(duration_s);
  cfg.max_overruns = std::numeric_limits<int>::max();  // a loaded machine's stalls: no trip
  cfg.rearm = rearm;
  TunedRun out;
  out.tuner = std::make_shared<rt::Tuner>(TuningModelFor(c, cfg.controller, cfg.limits), "t");
  cfg.tuner = out.tuner;
  rt::SimulatedLoopPlant plant(EffectivePlantParams(c), c.x0);
  const fs::path path = Temp("cpdip_rt_tuned.log");
  PeriodCounter counter;
  {
    runlog::Writer log(path, "{}");
    out.tuner->SetLog(&log);
    std::thread helper([&] {
      // (bounded: the loop passes `at` within its duration, or the wait ends)
      const auto until =
          std::chrono::steady_clock::now() + std::chrono::duration<double>(duration_s + 10);
      while (counter.cycle.load(std::memory_order_acquire) < at &&
             std::chrono::steady_clock::now() < until) {
        std::this_thread::sleep_for(1ms);
      }
      out.answer = out.tuner->Set(set, TuningSource::kPage, "t");
    });
    t_allocations = 0;
    rt::RunLoop(cfg, plant, &log, nullptr, out.result, &counter);
    t_counting = false;
    out.allocations = t_allocations;
    helper.join();
    out.tuner->SetLog(nullptr);
    log.Close();
  }
  out.scan = runlog::ScanFile(path);
  fs::remove(path);
  return out;
}

// A set handed over mid-run: no allocation on the loop's thread across it
// (the tap counts from the first period on), taken whole within 2 periods
// of its acceptance, as the log's records say.
TEST(Runner, AHandOverAllocatesNothingAndTakesEffectWithinTwoPeriods) {
  const TunedRun r = RunTuned(
      1.0, 300, {ParameterAssignment{"/cpdip/controller/x_ref", {0.01, 0, 0, 0, 0, 0}, false}},
      false);
  ASSERT_TRUE(r.answer.outcome.accepted) << r.answer.outcome.message;
  EXPECT_EQ(r.allocations, 0);
  EXPECT_EQ(r.result.tuning.applied, 1u);
  EXPECT_EQ(r.result.stopped_by, rt::StoppedBy::kDuration);
  const runlog::ParamRecord* accepted = nullptr;
  const runlog::ParamRecord* applied = nullptr;
  for (const runlog::ParamRecord& p : r.scan.params) {
    if (p.verdict == static_cast<std::uint8_t>(TuningVerdict::kAccepted)) accepted = &p;
    if (p.verdict == static_cast<std::uint8_t>(TuningVerdict::kApplied)) applied = &p;
  }
  ASSERT_TRUE(accepted && applied);
  EXPECT_EQ(accepted->request, applied->request);
  EXPECT_LE(applied->cycle - accepted->cycle, 2u);
  EXPECT_EQ(applied->new_value[0], 0.01);
  EXPECT_EQ(applied->source, static_cast<std::uint8_t>(TuningSource::kPage));
}

// The undo: a window tightened to 0.1 mrad (accepted: limits may tighten)
// trips the loop at once; the change is blamed, and the session puts the
// links back, clears the trip and arms again on the last good set (the
// window in force before), which then runs to the end.
TEST(Runner, ATripSoonAfterAChangeRevertsAndTheNextArmRunsTheLastGoodSet) {
  const double window = EffectiveSupervisorLimits(Preset("fig6")).angle_window_rad;
  const TunedRun r = RunTuned(
      3.0, 500, {ParameterAssignment{"/cpdip/limits/angle_window_rad", {1e-4}, false}}, true);
  ASSERT_TRUE(r.answer.outcome.accepted) << r.answer.outcome.message;
  EXPECT_EQ(r.result.tuning.trips, 1u);
  EXPECT_EQ(r.result.tuning.last_trip.reason, TripReason::kAngleWindow);
  EXPECT_EQ(r.result.tuning.reverted, 1u);
  EXPECT_EQ(r.result.tuning.last_reverted, r.answer.request);
  EXPECT_EQ(r.result.tuning.rearms, 1u);
  EXPECT_EQ(r.result.tuning.in_force, 0u);  // the run's start: the last good set
  EXPECT_EQ(r.result.stopped_by, rt::StoppedBy::kDuration);
  EXPECT_EQ(r.result.trip.reason, TripReason::kNone);  // running at the end
  EXPECT_EQ(r.tuner->InForce().limits.angle_window_rad, window);
  int reverted = 0, arms = 0;
  for (const runlog::ParamRecord& p : r.scan.params) {
    if (p.verdict == static_cast<std::uint8_t>(TuningVerdict::kReverted)) {
      ++reverted;
      EXPECT_EQ(p.request, r.answer.request);
      EXPECT_EQ(p.old_value[0], 1e-4);
      EXPECT_EQ(p.new_value[0], window);
    }
  }
  for (const runlog::EventRecord& e : r.scan.events) arms += e.kind == runlog::EventKind::kArm;
  EXPECT_EQ(reverted, 1);
  EXPECT_EQ(arms, 2);  // at the start, and again on the last good set
}

TEST(Runner, ConsecutiveOverrunsSkipWholePeriodsThenTrip) {
  rt::RunnerConfig cfg = Fig6Runner(1.0);
  cfg.max_overruns = 5;
  cfg.limits.stale_after_s = std::numeric_limits<double>::infinity();
  SlowPlant plant;
  rt::RunnerResult r;
  rt::RunLoop(cfg, plant, nullptr, nullptr, r);
  EXPECT_EQ(r.stopped_by, rt::StoppedBy::kTrip);
  EXPECT_EQ(r.trip.reason, TripReason::kOverrun);
  EXPECT_EQ(r.overruns, 5u);
  EXPECT_EQ(r.executed, 5u);
  // each 1.6 ms period passed over the deadline inside it, but for the last,
  // whose overrun tripped: 5 periods run and at least 4 passed over
  EXPECT_GE(r.skipped, 4u);
  EXPECT_GE(r.cycles, 9u);
  EXPECT_GE(r.compute.QuantileNs(0.5), 1'600'000);
}

// The rig in process, with stalls: the first Read at or after each of the
// periods `at` takes 3.5 ms, so that the loop overruns there and passes at
// least 3 deadlines over (the period counted through Elapse, which is told of
// every period since the last Read, run or passed over)
class StallingPlant final : public rt::LoopPlant {
 public:
  StallingPlant(const SimulationConfig& c, std::vector<std::uint64_t> at)
      : plant_(EffectivePlantParams(c), c.x0), at_(std::move(at)) {}
  Measurement Read() noexcept override {
    if (next_ < at_.size() && period_ >= at_[next_]) {
      ++next_;
      const std::int64_t until = rt::NowNs() + 3'500'000;
      while (rt::NowNs() < until) {
      }
    }
    return plant_.Read();
  }
  void Write(double u_v) noexcept override { plant_.Write(u_v); }
  void Elapse(int periods, double period_s, bool held) override {
    period_ += static_cast<std::uint64_t>(periods);
    plant_.Elapse(periods, period_s, held);
  }
  const State* true_state() const noexcept override { return plant_.true_state(); }

 private:
  rt::SimulatedLoopPlant plant_;
  std::vector<std::uint64_t> at_;
  std::size_t next_ = 0;
  std::uint64_t period_ = 0;
};

// A logged run's overruns replayed offline: the simulator told of the periods
// the loop passed over (SimulationConfig::passed_over, `simulate --skip-at`,
// read off the log's cycle numbers) gives every record's true state and
// command bit for bit, the real-time loop and the simulator being two
// implementations of the period. Without them the replay parts at the stall.
TEST(Runner, APeriodPassedOverIsReplayedBySimulateWhenToldOfIt) {
  SimulationConfig c = Preset("fig6");
  c.duration_s = 1.0;
  rt::RunnerConfig cfg = Fig6Runner(c.duration_s);
  cfg.max_overruns = std::numeric_limits<int>::max();  // a loaded machine's stalls: no trip
  // one stall mid-run, one that runs past the end (periods 996.. of 1000)
  StallingPlant plant(c, {400, 996});
  const fs::path path = Temp("cpdip_rt_passed_over.log");
  rt::RunnerResult r;
  {
    runlog::Writer log(path, "{}");
    rt::RunLoop(cfg, plant, &log, nullptr, r);
    log.Close();
    ASSERT_EQ(log.stats().dropped, 0u);
  }
  const runlog::Scan scan = runlog::ScanFile(path);
  fs::remove(path);
  ASSERT_EQ(r.stopped_by, rt::StoppedBy::kDuration);
  ASSERT_EQ(scan.cycles.size(), r.executed);
  std::uint64_t gaps = 0;
  bool at_stall = false;
  for (std::size_t i = 1; i < scan.cycles.size(); ++i) {
    const std::uint64_t a = scan.cycles[i - 1].cycle, b = scan.cycles[i].cycle;
    if (b == a + 1) continue;
    c.passed_over.push_back({static_cast<std::int64_t>(a), static_cast<std::int64_t>(b - a - 1)});
    gaps += b - a - 1;
    at_stall = at_stall || b - a - 1 >= 3;  // (the stall at period 400)
  }
  // a loaded machine may overrun in the last periods too: those passed over
  // after the last one logged, to the run's end, leave no jump in the log
  const std::uint64_t periods = static_cast<std::uint64_t>(std::lround(c.duration_s / 1e-3));
  ASSERT_FALSE(scan.cycles.empty());
  const std::uint64_t last = scan.cycles.back().cycle;
  ASSERT_LT(last, periods);
  if (last + 1 < periods) {
    c.passed_over.push_back(
        {static_cast<std::int64_t>(last), static_cast<std::int64_t>(periods - last - 1)});
    gaps += periods - last - 1;
  }
  EXPECT_EQ(scan.cycles.front().cycle, 0u);  // the first period always runs
  EXPECT_EQ(gaps, r.skipped);                // the log's jumps are the loop's overruns
  ASSERT_TRUE(at_stall) << "the 3.5 ms stall passed at least 3 deadlines over";

  const auto differing = [&](const SimulationResult& sim) {
    std::map<std::uint64_t, const Sample*> by_cycle;
    for (const Sample& x : sim.trajectory) {
      by_cycle[static_cast<std::uint64_t>(std::llround(x.t / 1e-3))] = &x;
    }
    std::size_t differ = 0;
    for (const runlog::CycleRecord& rec : scan.cycles) {
      const auto it = by_cycle.find(rec.cycle);
      if (it == by_cycle.end()) {
        ++differ;
        continue;
      }
      for (int j = 0; j < 6; ++j) differ += it->second->x[j] != rec.true_state[j] ? 1 : 0;
      differ += it->second->u != rec.u_v ? 1 : 0;
    }
    return differ;
  };
  const SimulationResult told = Simulate(c);
  EXPECT_EQ(told.skipped_periods, static_cast<std::int64_t>(gaps));
  EXPECT_EQ(told.trajectory.size(), scan.cycles.size() + 1);  // and the sample at the end
  EXPECT_EQ(differing(told), 0u) << "of " << scan.cycles.size() << " records";
  c.passed_over.clear();
  EXPECT_GT(differing(Simulate(c)), 0u);  // the replay must know of them
}

TEST(RuntimeLog, AFullRingDropsAndTheLogSaysHowMany) {
  const fs::path path = Temp("cpdip_rt_dropout.log");
  runlog::Writer w(path, "{}", {}, 4);
  runlog::CycleRecord c;
  for (int i = 0; i < 1000; ++i) {
    c.cycle = static_cast<std::uint64_t>(i);
    w.Push(c);  // far faster than a writer that drains every 5 ms
  }
  w.Close();
  const std::uint64_t dropped = w.stats().dropped;
  EXPECT_GT(dropped, 0u);
  const runlog::Scan s = runlog::ScanFile(path);
  ASSERT_FALSE(s.first_damaged_byte.has_value());
  EXPECT_EQ(s.cycles.size() + dropped, 1000u);
  double logged = 0.0;
  for (const auto& e : s.events) {
    if (e.kind == runlog::EventKind::kDropout) logged += e.value;
  }
  EXPECT_EQ(logged, static_cast<double>(dropped));
  fs::remove(path);
}

// A log's periods the runner passed over (an overrun) are in the run the
// fit reads: the drive held the command before them (`plant serve` and a
// firmware hold it), their readings missing; a gap of more than 50 periods
// ends the stretch
TEST(RuntimeLog, TheRunReadBackBridgesPeriodsPassedOver) {
  const fs::path path = Temp("cpdip_rt_gaps.log");
  {
    runlog::Writer w(path, "{}", {}, 4096);
    runlog::CycleRecord c;
    c.supervisor = static_cast<std::uint8_t>(SupervisorState::kRunning);
    c.flags = runlog::kCycleFresh;
    for (std::uint64_t k = 0; k < 1000; ++k) {
      if ((k >= 500 && k < 503) || (k >= 800 && k < 860)) continue;
      c.cycle = k;
      c.t_s = 1e-3 * static_cast<double>(k);
      c.u_v = static_cast<double>(k);
      w.Push(c);
    }
    w.Close();
  }
  const docs::LoadedRun r = docs::LoadRunLog(path);
  // 0 .. 799, the three passed over at 500 among them; 860 .. 999 the shorter
  ASSERT_EQ(r.run.size(), 800u);
  EXPECT_EQ(r.skipped, 140u);
  EXPECT_EQ(r.run.period_s, 1e-3);
  for (std::size_t k = 0; k < 800; ++k) {
    const bool passed_over = k >= 500 && k < 503;
    EXPECT_EQ(r.run.Fresh(k), !passed_over) << k;
    EXPECT_EQ(r.run.u_v[k], passed_over ? 499.0 : static_cast<double>(k)) << k;
    EXPECT_NEAR(r.run.t_s[k], 1e-3 * static_cast<double>(k), 1e-12) << k;
  }
  fs::remove(path);
}

// ---------------------------------------------------------------- loopback, in process

// the test as the plant: a socket that answers a UdpPlant
class UdpPlantOn : public ::testing::TestWithParam<std::string> {};

TEST_P(UdpPlantOn, GarbageTruncatedReplayedAndForeignDatagramsAreRejected) {
  const std::string host = GetParam();  // 127.0.0.1 or [::1]
  std::optional<rt::UdpSocket> bound;
  try {
    bound.emplace(rt::ParseEndpoint(host + ":0", "test"));
  } catch (const InputError& e) {
    GTEST_SKIP() << "no " << host << " on this machine: " << e.what();
  }
  rt::UdpSocket& fake_plant = *bound;
  const rt::Endpoint plant_at =
      rt::ParseEndpoint(host + ":" + std::to_string(fake_plant.local_port()), "test");
  rt::UdpPlant runner(plant_at);
  runner.Begin(rt::NowNs());
  const rt::Endpoint runner_at =
      rt::ParseEndpoint(host + ":" + std::to_string(runner.local_port()), "test");
  rt::UdpSocket stranger(rt::ParseEndpoint(host + ":0", "test"));

  std::array<std::uint8_t, protocol::kMeasurementSize> good;
  protocol::MeasurementDatagram m = SomeMeasurement();
  m.sequence = 5;
  m.counts = {10, 20, 30};
  protocol::Encode(m, good);
  ASSERT_TRUE(fake_plant.SendTo(runner_at, good));
  // (loopback delivers in the kernel's own time: a loaded machine's softirq
  // thread may take a while, so each read waits for what was sent, up to 10 s)
  const auto read_until = [&](auto done) {
    Measurement m = runner.Read();
    for (int i = 0; i < 10000 && !done(); ++i) {
      std::this_thread::sleep_for(1ms);
      const Measurement next = runner.Read();
      if (runner.fresh()) m = next;
    }
    return m;
  };
  Measurement first = read_until([&] { return runner.packets().received >= 1; });
  EXPECT_EQ(runner.packets().received, 1u);
  EXPECT_EQ(first.positions[1], 20.0);

  // replayed, truncated, garbage, another version, and a good one from a stranger
  auto old_version = good;
  old_version[4] = 0;
  std::array<std::uint8_t, 13> garbage{1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13};
  EXPECT_TRUE(fake_plant.SendTo(runner_at, good));
  EXPECT_TRUE(fake_plant.SendTo(runner_at, {good.data(), 30}));
  EXPECT_TRUE(fake_plant.SendTo(runner_at, garbage));
  EXPECT_TRUE(fake_plant.SendTo(runner_at, old_version));
  protocol::MeasurementDatagram foreign = m;
  foreign.sequence = 6;
  foreign.counts = {0, 999, 0};
  std::array<std::uint8_t, protocol::kMeasurementSize> fb;
  protocol::Encode(foreign, fb);
  EXPECT_TRUE(stranger.SendTo(runner_at, fb));
  bool taken = false;
  const Measurement after = read_until([&] {
    taken = taken || runner.fresh();
    return runner.packets().rejected + runner.packets().received >= 6;
  });
  EXPECT_FALSE(taken || runner.fresh());  // nothing new was taken
  EXPECT_EQ(after.positions[1], 20.0);    // and nothing changed
  EXPECT_EQ(runner.packets().rejected, 5u);
  EXPECT_EQ(runner.packets().received, 1u);
}
INSTANTIATE_TEST_SUITE_P(Loopback, UdpPlantOn, ::testing::Values("127.0.0.1", "[::1]"),
                         [](const auto& info) { return info.index == 0 ? "IPv4" : "IPv6"; });

// the test as the runner: a command, then garbage and replays at the plant server
// the stand-in in process, for `duration_s`, on a loopback port (its
// thread joined by the caller); no real-time settings
struct InProcessServer {
  rt::PlantServerResult result;
  std::atomic<std::uint16_t> port{0};
  std::thread thread;
  rt::Endpoint at;
};
void StartServer(InProcessServer& s, const SimulationConfig& c, double duration_s) {
  rt::PlantServerConfig cfg;
  cfg.plant = EffectivePlantParams(c);
  cfg.x0 = c.x0;
  cfg.listen = rt::ParseEndpoint("127.0.0.1:0", "test");
  cfg.duration_s = duration_s;
  cfg.realtime.fifo_priority = 0;
  cfg.realtime.lock_memory = false;
  cfg.realtime.cpu = -2;
  s.thread = std::thread([&s, cfg] {
    rt::ServePlant(cfg, nullptr, s.result, [&s](std::uint16_t p) { s.port.store(p); });
  });
  while (s.port.load() == 0) std::this_thread::sleep_for(1ms);
  s.at = rt::ParseEndpoint("127.0.0.1:" + std::to_string(s.port.load()), "t");
}

// ---------------------------------------------------------------- plant serve's faults

// A scripted hardware layer for the faults' layer to wrap: a queue of
// datagrams to receive, the sends it took (or refused), encoders on a ramp.
struct ScriptedHal {
  std::vector<std::vector<std::uint8_t>> queue;  // received front first
  std::vector<std::vector<std::uint8_t>> sent;
  int receive_error = 0, send_error = 0;  // returned instead, when not 0
  std::int32_t ramp = 0;
  cpdip_fw_hal hal{};
  ScriptedHal() {
    hal.context = this;
    hal.read_encoders = [](void* c, std::int32_t counts[3]) {
      auto& s = *static_cast<ScriptedHal*>(c);
      ++s.ramp;
      for (int i = 0; i < 3; ++i) counts[i] = s.ramp * (i + 1);
      return CPDIP_FW_OK;
    };
    hal.write_drive = [](void*, float) { return CPDIP_FW_OK; };
    hal.receive = [](void* c, std::uint8_t* buf, std::size_t cap, cpdip_fw_peer* from) -> long {
      auto& s = *static_cast<ScriptedHal*>(c);
      if (s.receive_error != 0) return s.receive_error;
      if (s.queue.empty()) return CPDIP_FW_E_EMPTY;
      const std::vector<std::uint8_t> d = s.queue.front();
      s.queue.erase(s.queue.begin());
      std::copy_n(d.begin(), std::min(d.size(), cap), buf);
      from->size = 1;
      from->bytes[0] = 7;
      return static_cast<long>(d.size());
    };
    hal.send = [](void* c, const cpdip_fw_peer*, const std::uint8_t* buf, std::size_t n) {
      auto& s = *static_cast<ScriptedHal*>(c);
      if (s.send_error != 0) return s.send_error;
      s.sent.emplace_back(buf, buf + n);
      return CPDIP_FW_OK;
    };
    hal.now_ns = [](void*) -> std::uint64_t { return 42; };
  }
};

std::array<std::uint8_t, CPDIP_FW_MEASUREMENT_SIZE> MeasurementBytes(std::uint32_t seq) {
  std::array<std::uint8_t, CPDIP_FW_MEASUREMENT_SIZE> b{};
  cpdip_fw_measurement m{};
  m.sequence = seq;
  cpdip_fw_encode_measurement(&m, b.data());
  return b;
}

// The loss fault on the way in: a dropped datagram is counted and the next
// one read, every datagram either read or dropped; the layer's own seed
// makes the draw the same each run (its share is then checked against the
// binomial's 5 sigma, a statement about the generator, not luck).
TEST(PlantFaults, LossDropsDatagramsOnTheWayInAndCountsThem) {
  ScriptedHal inner;
  for (int i = 0; i < 10000; ++i) inner.queue.push_back({static_cast<std::uint8_t>(i)});
  rt::PlantFaults f;
  f.loss = 0.3;
  rt::FaultyHal faulty(f, inner.hal, 1e-3);
  faulty.BeginPeriod(0.0);
  std::uint8_t buf[8];
  cpdip_fw_peer from{};
  long read = 0, n = 0;
  while ((n = faulty.hal()->receive(faulty.hal()->context, buf, sizeof buf, &from)) >= 0) ++read;
  EXPECT_EQ(n, CPDIP_FW_E_EMPTY);
  EXPECT_EQ(read + static_cast<long>(faulty.counts().commands_dropped), 10000);
  EXPECT_NEAR(static_cast<double>(faulty.counts().commands_dropped), 3000.0,
              5.0 * std::sqrt(10000 * 0.3 * 0.7));
  inner.receive_error = CPDIP_FW_E_LINK;  // the link's own failure passes through
  EXPECT_EQ(faulty.hal()->receive(faulty.hal()->context, buf, sizeof buf, &from), CPDIP_FW_E_LINK);
}

// Duplicates, the delay and a crash on the way out: a measurement leaves no
// earlier than its delay (guaranteed: the clock is monotonic), twice with
// duplicate = 1; a crashed plant reads and sends nothing (its queue stays);
// the link's failure to send is the layer's result.
TEST(PlantFaults, MeasurementsLeaveAfterTheirDelayDuplicatedAndNotAtAllOnceCrashed) {
  ScriptedHal inner;
  rt::PlantFaults f;
  f.delay_s = 0.005;
  f.duplicate = 1.0;
  f.crash_at_s = 1.0;
  rt::FaultyHal faulty(f, inner.hal, 1e-3);
  const cpdip_fw_hal& h = *faulty.hal();
  cpdip_fw_peer to{};
  faulty.BeginPeriod(0.0);
  const std::int64_t t0 = rt::NowNs();
  ASSERT_EQ(h.send(h.context, &to, MeasurementBytes(1).data(), CPDIP_FW_MEASUREMENT_SIZE),
            CPDIP_FW_OK);
  if (rt::NowNs() - t0 < 5'000'000) {
    EXPECT_TRUE(inner.sent.empty());  // not before its delay
  }
  std::this_thread::sleep_for(6ms);
  ASSERT_EQ(h.send(h.context, &to, MeasurementBytes(2).data(), CPDIP_FW_MEASUREMENT_SIZE),
            CPDIP_FW_OK);
  // the first's two copies are due; the second's are not (unless this
  // thread slept 5 ms more)
  ASSERT_GE(inner.sent.size(), 2u);
  cpdip_fw_measurement m{};
  for (std::size_t i = 0; i < 2; ++i) {
    ASSERT_EQ(cpdip_fw_decode_measurement(inner.sent[i].data(), inner.sent[i].size(), &m),
              CPDIP_FW_OK);
    EXPECT_EQ(m.sequence, 1u);
  }
  EXPECT_EQ(faulty.counts().measurements_duplicated, 2u);
  EXPECT_EQ(faulty.counts().measurements_sent, inner.sent.size());
  // the link refuses: the layer says so
  std::this_thread::sleep_for(6ms);
  inner.send_error = CPDIP_FW_E_LINK;
  EXPECT_EQ(h.send(h.context, &to, MeasurementBytes(3).data(), CPDIP_FW_MEASUREMENT_SIZE),
            CPDIP_FW_E_LINK);
  inner.send_error = 0;
  // crashed: nothing read (the queue stays), nothing sent
  faulty.BeginPeriod(1.0);
  EXPECT_TRUE(faulty.crashed());
  inner.queue.push_back({1, 2, 3});
  std::uint8_t buf[8];
  cpdip_fw_peer from{};
  EXPECT_EQ(h.receive(h.context, buf, sizeof buf, &from), CPDIP_FW_E_EMPTY);
  EXPECT_EQ(inner.queue.size(), 1u);
  const std::size_t before = inner.sent.size();
  std::this_thread::sleep_for(6ms);
  EXPECT_EQ(h.send(h.context, &to, MeasurementBytes(4).data(), CPDIP_FW_MEASUREMENT_SIZE),
            CPDIP_FW_OK);
  EXPECT_EQ(inner.sent.size(), before);
}

// The encoders' faults: frozen from freeze_at at the first frozen reading
// while the rig goes on; link 1 jumped by jump_counts from jump_at.
TEST(PlantFaults, EncodersFreezeAndJumpAtTheirTimes) {
  ScriptedHal inner;
  rt::PlantFaults f;
  f.freeze_at_s = 0.002;
  f.jump_at_s = 0.001;
  f.jump_counts = 100;
  rt::FaultyHal faulty(f, inner.hal, 1e-3);
  const cpdip_fw_hal& h = *faulty.hal();
  std::int32_t c[3];
  faulty.BeginPeriod(0.0);
  ASSERT_EQ(h.read_encoders(h.context, c), CPDIP_FW_OK);
  EXPECT_EQ(c[1], 2);  // ramp 1: 1, 2, 3
  faulty.BeginPeriod(0.001);
  h.read_encoders(h.context, c);
  EXPECT_EQ(c[0], 2);
  EXPECT_EQ(c[1], 4 + 100);
  faulty.BeginPeriod(0.002);
  h.read_encoders(h.context, c);  // ramp 3, frozen here
  faulty.BeginPeriod(0.003);
  h.read_encoders(h.context, c);  // ramp 4
  EXPECT_EQ(c[0], 3);
  EXPECT_EQ(c[1], 6 + 100);
  EXPECT_EQ(c[2], 9);
  EXPECT_EQ(inner.ramp, 4);
}

// The firmware's own period over the faults' layer: a plant crashed after
// an armed command reads no more, so its watchdog zeroes the drive in the
// 20th period, as a board's would with its network gone.
TEST(PlantFaults, TheFirmwaresPeriodOverTheLayerTripsItsWatchdogWhenCrashed) {
  ScriptedHal inner;
  std::array<std::uint8_t, CPDIP_FW_COMMAND_SIZE> cmd{};
  cpdip_fw_command c{1, CPDIP_FW_FLAG_ARM, 0, 2.0f};
  cpdip_fw_encode_command(&c, cmd.data());
  inner.queue.emplace_back(cmd.begin(), cmd.end());
  rt::PlantFaults f;
  f.crash_at_s = 0.001;
  rt::FaultyHal faulty(f, inner.hal, 1e-3);
  cpdip_fw_plant fw;
  const cpdip_fw_plant_config config{20u, 10.0f};
  ASSERT_EQ(cpdip_fw_plant_init(&fw, &config), CPDIP_FW_OK);
  std::uint32_t status = 0;
  faulty.BeginPeriod(0.0);
  EXPECT_EQ(cpdip_fw_serve_period(&fw, faulty.hal(), 0, &status), CPDIP_FW_OK);
  EXPECT_EQ(status, CPDIP_FW_STATUS_HEALTHY | CPDIP_FW_STATUS_ARMED);
  EXPECT_EQ(inner.sent.size(), 1u);
  inner.queue.emplace_back(cmd.begin(), cmd.end());  // never read: crashed
  for (std::uint64_t k = 1; k < 20; ++k) {
    faulty.BeginPeriod(1e-3 * static_cast<double>(k));
    cpdip_fw_serve_period(&fw, faulty.hal(), k, &status);
  }
  EXPECT_TRUE(fw.armed);
  faulty.BeginPeriod(0.020);
  cpdip_fw_serve_period(&fw, faulty.hal(), 20, &status);
  EXPECT_FALSE(fw.armed);
  EXPECT_EQ(fw.drive_v, 0.0f);
  EXPECT_EQ(fw.counts.watchdog_trips, 1u);
  EXPECT_EQ(inner.sent.size(), 1u);   // nothing sent since the crash
  EXPECT_EQ(inner.queue.size(), 1u);  // nor read
}

TEST(PlantServer, GarbageAndReplaysChangeNothingAndTheWatchdogZeroesTheDrive) {
  InProcessServer server;
  // (time to spare: the commands go in its first 100 ms)
  StartServer(server, Preset("fig6"), 1.0);
  const rt::PlantServerResult& r = server.result;
  const rt::Endpoint& plant_at = server.at;
  rt::UdpSocket runner(rt::ParseEndpoint("127.0.0.1:0", "test"));
  std::array<std::uint8_t, protocol::kCommandSize> cmd;
  protocol::Encode(protocol::CommandDatagram{1, protocol::kFlagArm, 0, 0.5f}, cmd);
  ASSERT_TRUE(runner.SendTo(plant_at, cmd));
  std::this_thread::sleep_for(50ms);
  // replays of the same command, a truncated one and garbage: none applied
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(runner.SendTo(plant_at, cmd));
  ASSERT_TRUE(runner.SendTo(plant_at, {cmd.data(), 31}));
  std::array<std::uint8_t, 32> garbage{};
  garbage.fill(0xA5);
  ASSERT_TRUE(runner.SendTo(plant_at, garbage));
  server.thread.join();
  EXPECT_EQ(r.commands.applied, 1u);
  EXPECT_EQ(r.commands.rejected, 5u);
  // the one armed command released the links; after 20 periods without a
  // valid command the watchdog zeroed the drive, in the 20th, or, when the
  // server was stalled past it (a loaded machine: it passes missed periods
  // over, as a rig's time does not wait), in the first period it ran after
  // (1e-9: the times are whole periods times 1e-3 s, exact to rounding)
  ASSERT_TRUE(r.first_armed_at_s && r.watchdog_at_s && r.watchdog_last_command_at_s);
  EXPECT_EQ(r.watchdog_trips, 1u);
  const double quiet_s = *r.watchdog_at_s - *r.watchdog_last_command_at_s;
  EXPECT_GE(quiet_s, 20 * 1e-3 - 1e-9);
  EXPECT_LE(quiet_s, static_cast<double>(20 + r.skipped) * 1e-3 + 1e-9) << r.skipped << " skipped";
}

// A rig switched on hanging (its rig file's link1_zero, link2_zero =
// "hanging") reads zero counts there: the stand-in sends counts from that
// zero, and the controller's mapping (half a turn added) gives th1 = pi
TEST(PlantServer, ARigSwitchedOnHangingSendsCountsFromThereAndTheRunnerMapsThemBack) {
  SimulationConfig c = Preset("fig6");
  c.rig.encoders.link1_zero_hanging = true;
  c.rig.encoders.link2_zero_hanging = true;
  c.x0 << 0.0, std::numbers::pi, 0.0, 0.0, 0.0, 0.0;
  InProcessServer server;
  StartServer(server, c, 0.5);
  const rt::Endpoint& plant_at = server.at;
  rt::UdpSocket runner(rt::ParseEndpoint("127.0.0.1:0", "test"));
  std::array<std::uint8_t, protocol::kCommandSize> cmd;
  protocol::Encode(protocol::CommandDatagram{1, 0, 0, 0.0f}, cmd);  // disarmed: held still
  ASSERT_TRUE(runner.SendTo(plant_at, cmd));
  std::optional<protocol::MeasurementDatagram> got;
  const auto until = std::chrono::steady_clock::now() + 5s;
  while (!got && std::chrono::steady_clock::now() < until) {
    std::array<std::uint8_t, 256> buffer;
    rt::Endpoint from;
    const long n = runner.Receive(buffer, from);
    protocol::MeasurementDatagram d;
    if (n > 0 &&
        protocol::Decode(std::span<const std::uint8_t>(buffer.data(), static_cast<std::size_t>(n)),
                         d) == protocol::DecodeError::kNone) {
      got = d;
    } else {
      std::this_thread::sleep_for(1ms);
    }
  }
  server.thread.join();
  ASSERT_TRUE(got) << "no measurement within 5 s";
  // hanging at rest is where both encoders were switched on: 0 counts each
  // (the cart's too: it stands at x = 0). Link 1 within one count: pi lies
  // on a count boundary of the simulated encoder (it floors th1 / res, and
  // pi / res = 2000 in exact arithmetic falls either side in rounding)
  EXPECT_EQ(got->counts[0], 0);
  EXPECT_LE(std::abs(got->counts[1]), 1);
  EXPECT_EQ(got->counts[2], 0);
  // the runner's side: half a turn of link 1's counts (4000 a turn: 2000),
  // none on link 2 (both zeros hanging: th2 = 0 there)
  const ControllerParams p = ControllerParams::FromRig(c.rig);
  EXPECT_EQ(p.zero_counts, Eigen::Vector3d(0.0, 2000.0, 0.0));
  Controller controller(p);
  Measurement m;
  m.in_counts = true;
  m.positions << 0.0, 0.0, 0.0;
  controller.Reset(m);
  const ControllerOutput out = controller.Step(m);
  EXPECT_NEAR(out.estimate[1], std::numbers::pi, 1e-15);
  EXPECT_EQ(out.estimate[2], 0.0);
  // link 2 switched on upright over a hanging link 1 (folded): th2 = -pi at
  // zero counts, 6000 of its 12000 a turn
  c.rig.encoders.link2_zero_hanging = false;
  EXPECT_EQ(ControllerParams::FromRig(c.rig).zero_counts, Eigen::Vector3d(0.0, 2000.0, -6000.0));
}

// ---------------------------------------------------------------- the program
//
// These run real processes at real time, on a machine that may be loaded
// (ctest -j2, a CPU hog on every core: scripts/stress.sh), under the
// sanitizers, on a VM that may stop a process for tens of milliseconds. So
// each test says to the runner what its run needs and checks why a run
// ended:
//  - a run whose test is not about the machine's timing takes kUntimed (no
//    trip on overruns or on a silent plant; the tests of those trips set
//    their own limits);
//  - a fault (a signal, a killed peer) is delivered once the log shows the
//    run where the test needs it (started, armed), and only to a process
//    still running;
//  - a run that can still end early by the machine's timing alone (a stall
//    long enough for the rig to move far on its held command) is read for
//    why it ended, and run once more when its timing explains it, saying so
//    (Retrying); a second such end fails the test.

// no trip on overruns or silence: for runs whose test is about something else
const std::vector<std::string> kUntimed = {"--max-overruns", "1000000000", "--silence-limit",
                                           "1000000000"};

std::vector<std::string> Args(std::vector<std::string> a, const std::vector<std::string>& more) {
  a.insert(a.end(), more.begin(), more.end());
  return a;
}

// a spawned `cpdip`; its exit status once reaped (by Exited or Wait)
struct Proc {
  pid_t pid = -1;
  fs::path out, err;
  mutable std::optional<int> status;
};

Proc Spawn(const std::string& name, const std::vector<std::string>& args) {
  Proc p;
  p.out = Temp("cpdip_rt_" + name + "_out");
  p.err = Temp("cpdip_rt_" + name + "_err");
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, p.out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, 2, p.err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  std::vector<std::string> all = {CPDIP_CLI_PATH};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  EXPECT_EQ(posix_spawn(&p.pid, CPDIP_CLI_PATH, &fa, nullptr, argv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&fa);
  return p;
}

std::string Slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

int Code(int status) { return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status); }

// whether the process has ended (and then reaps it)
bool Exited(const Proc& p) {
  if (p.status) return true;
  int status = 0;
  if (waitpid(p.pid, &status, WNOHANG) != p.pid) return false;
  p.status = status;
  return true;
}

// the exit code, or 128 + the signal; gives up (kills) after `limit`
int Wait(const Proc& p, std::chrono::seconds limit = 60s) {
  const auto until = std::chrono::steady_clock::now() + limit;
  while (!Exited(p)) {
    if (std::chrono::steady_clock::now() > until) {
      kill(p.pid, SIGKILL);
      int status = 0;
      waitpid(p.pid, &status, 0);
      p.status = status;
      ADD_FAILURE() << "a process outlived its " << limit.count() << " s limit";
      break;
    }
    std::this_thread::sleep_for(5ms);
  }
  return Code(*p.status);
}

// the log of a running process, polled until `ready` holds of it (true), the
// process ends or `limit` passes (false)
template <class Ready>
bool WaitForLog(const Proc& p, const fs::path& log, Ready ready, std::chrono::seconds limit = 60s) {
  const auto until = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < until) {
    const bool ended = Exited(p);
    if (fs::exists(log)) {
      const std::vector<std::uint8_t> bytes = ReadBytes(log);
      if (ready(runlog::ScanBytes(bytes))) return true;
    }
    if (ended) return false;
    std::this_thread::sleep_for(10ms);
  }
  return false;
}

// the armed run's log holds `periods` cycles past the arming
auto ArmedFor(std::uint64_t periods) {
  return [periods](const runlog::Scan& s) {
    for (const auto& e : s.events) {
      if (e.kind == runlog::EventKind::kArm) {
        return !s.cycles.empty() && s.cycles.back().cycle >= e.cycle + periods;
      }
    }
    return false;
  };
}

// a run ended early (or a wait timed out) for a reason the machine's timing
// explains: say so; the test runs it once more
void Retrying(const std::string& why) {
  std::cerr << "[ RETRY    ] once, because the machine's timing explains the first run's end: "
            << why << "\n";
}

nlohmann::json Json(const Proc& p) {
  const std::string text = Slurp(p.out);
  nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  EXPECT_FALSE(j.is_discarded()) << "stdout: " << text << "\nstderr: " << Slurp(p.err);
  return j;
}

// the port a `plant serve` announced on stderr
std::string ServedPort(const Proc& p) {
  // (a sanitizer build on a loaded machine may take seconds to start, and
  // `plant serve --preset swingup` plans the swing-up by IPOPT before it
  // listens: under ASan, with a CPU hog per core and the MPI test beside it,
  // more than 30 s was seen in scripts/stress.sh; 120 s bounds it)
  for (int i = 0; i < 24000; ++i) {
    const std::string e = Slurp(p.err);
    const std::size_t at = e.find(" port ");
    if (at != std::string::npos && e.find('\n', at) != std::string::npos) {
      return e.substr(at + 6, e.find('\n', at) - at - 6);
    }
    if (Exited(p)) break;
    std::this_thread::sleep_for(5ms);
  }
  ADD_FAILURE() << "plant serve announced no port: " << Slurp(p.err);
  return "0";
}

// What the clock's jitter explains, exactly: replay the periods the loop
// ran (their indices in the log: an overrun passes deadlines over, and the
// rig then moves through them on the held command) with the library's own
// plant, controller and supervisor. Returns how many of the records' true
// states and commands differ from the replay's (0: bit for bit).
std::size_t ReplayDiffers(const SimulationConfig& c, const runlog::Scan& s) {
  SimulatedPlant plant(EffectivePlantParams(c), c.x0);
  Controller controller(EffectiveControllerParams(c));
  // the limits the run used, from its log's header (null: none, +inf)
  const nlohmann::json header = nlohmann::json::parse(s.header_json);
  const auto limit = [&](const char* key) {
    const auto& v = header["limits"][key];
    return v.is_null() ? std::numeric_limits<double>::infinity() : v.get<double>();
  };
  SupervisorLimits limits;
  limits.cart_travel_m = limit("cart_travel_m");
  limits.angle_window_rad = limit("angle_window_rad");
  limits.cart_rate_m_per_s = limit("cart_rate_m_per_s");
  limits.link_rate_rad_per_s = limit("link_rate_rad_per_s");
  limits.stale_after_s = limit("stale_after_s");
  Supervisor supervisor(limits);
  supervisor.Arm();
  std::size_t differ = 0;
  for (std::size_t i = 0; i < s.cycles.size(); ++i) {
    const runlog::CycleRecord& rec = s.cycles[i];
    for (std::uint64_t j = i == 0 ? rec.cycle : s.cycles[i - 1].cycle; j < rec.cycle; ++j) {
      plant.Advance(1e-3);  // one period at a time, as the loop's rig moves
    }
    // the deadlines passed over, as the runner tells its controller of them
    if (i > 0) controller.Skip(static_cast<std::int64_t>(rec.cycle - s.cycles[i - 1].cycle) - 1);
    const double t = static_cast<double>(rec.cycle) * 1e-3;
    const PeriodResult r = StepPeriod(plant, controller, supervisor, i == 0, t);
    for (int j = 0; j < 6; ++j) differ += plant.state()[j] != rec.true_state[j] ? 1 : 0;
    differ += r.u_v != rec.u_v ? 1 : 0;
  }
  return differ;
}

// `cpdip ARGS` against the in-process simulated rig, untimed (kUntimed), its
// JSON: run again once when it ended early after periods passed over (the
// rig moved on a held command while this machine stopped the loop; a run
// with none is simulate's, exactly)
nlohmann::json RunSimulatedRig(const std::string& name, const std::vector<std::string>& args) {
  const auto run_once = [&] {
    const Proc p = Spawn(name, Args(args, kUntimed));
    const int code = Wait(p);
    EXPECT_TRUE(code == 0 || code == 5) << code << ": " << Slurp(p.err);
    return Json(p);
  };
  nlohmann::json run = run_once();
  if (run["stopped_by"] != "duration" && run["skipped"].get<int>() > 0) {
    Retrying(fmt::format("{} after {} periods passed over", run["trip_detail"].dump(),
                         run["skipped"].get<int>()));
    run = run_once();
  }
  return run;
}

TEST(CliRun, TheSimulatedRigInRealTimeBalancesAsSimulateDoes) {
  const fs::path log = Temp("cpdip_rt_sim.log");
  const nlohmann::json run = RunSimulatedRig(
      "run_sim", {"run", "--preset", "fig6", "--duration", "10", "--json", "--log", log.string()});
  const Proc q = Spawn("sim", {"simulate", "--preset", "fig6", "--duration", "10", "--json"});
  ASSERT_EQ(Wait(q), 0) << Slurp(q.err);
  const nlohmann::json sim = Json(q);
  EXPECT_EQ(run["stopped_by"], "duration");
  EXPECT_FALSE(run["tripped"].get<bool>());
  EXPECT_EQ(run["cycles"].get<int>(), 10000);
  // the JSON contract of issue 11
  for (const char* key : {"cycles", "overruns", "tripped", "trip_reason", "trip_at_s", "stopped_by",
                          "latency_us", "compute_us", "packets", "ranges", "realtime", "log"}) {
    EXPECT_TRUE(run.contains(key)) << key;
  }
  for (const char* key : {"p50", "p99", "p999", "max"}) {
    EXPECT_TRUE(run["latency_us"].contains(key)) << key;
  }
  for (const char* key : {"p50", "p99", "max"}) EXPECT_TRUE(run["compute_us"].contains(key));
  for (const char* key : {"sent", "received", "lost", "late", "rejected"}) {
    EXPECT_TRUE(run["packets"].contains(key)) << key;
  }
  for (const char* key : {"sched_fifo", "memory_locked", "cpu"}) {
    EXPECT_TRUE(run["realtime"].contains(key)) << key;
  }
  // the figures are this machine's (a loaded one stretches them): only
  // their order is certain
  for (const char* h : {"latency_us", "compute_us"}) {
    EXPECT_LE(run[h]["p50"].get<double>(), run[h]["p99"].get<double>()) << h;
    EXPECT_LE(run[h]["p99"].get<double>(), run[h]["max"].get<double>()) << h;
  }
  EXPECT_GT(run["compute_us"]["max"].get<double>(), 0.0);

  // What the clock's jitter explains, exactly: replay the periods the loop
  // ran (their indices in the log: an overrun passes deadlines over, and the
  // rig then moves through them on the held command) with the library's own
  // plant, controller and supervisor. The true state and the command of every
  // record must be what the replay gives, bit for bit.
  const SimulationConfig c = Preset("fig6");
  const runlog::Scan s = runlog::ScanFile(log);
  ASSERT_EQ(s.cycles.size(), run["executed"].get<std::size_t>());
  EXPECT_EQ(nlohmann::json::parse(s.header_json)["limits"]["angle_window_rad"].get<double>(),
            c.angle_limit_rad);  // the rig's real limits by default
  const std::size_t differ = ReplayDiffers(c, s);
  EXPECT_EQ(differ, 0u) << "of " << s.cycles.size() << " records";

  // and with no period passed over, the run is simulate's: its ranges are
  // the encoders' floor-quantised readings of simulate's true ones (within a
  // count), its commands the same numbers
  if (run["skipped"].get<int>() == 0) {
    const ControllerParams cp = ControllerParams::FromRig(c.rig);
    const auto check = [&](const char* key, double count) {
      for (int i = 0; i < 2; ++i) {
        EXPECT_NEAR(run["ranges"][key][i].get<double>(), sim["ranges"][key][i].get<double>(), count)
            << key << "[" << i << "]";
      }
    };
    check("x_mm", cp.resolution[0] * 1e3 * 1.0001);
    check("th1_deg", cp.resolution[1] * kDegPerRad * 1.0001);
    check("th2_deg", cp.resolution[2] * kDegPerRad * 1.0001);
    check("u_v", 0.0);
  }
  fs::remove(log);
}

// The Kalman filter in the real-time loop (issue 29): it balances, and the
// log's every record is the library's loop with the same estimator, bit for
// bit (its prediction takes the command the supervisor wrote).
TEST(CliRun, TheKalmanFilterInRealTimeIsTheLibrarysLoop) {
  const fs::path log = Temp("cpdip_rt_kalman.log");
  const nlohmann::json run =
      RunSimulatedRig("run_kalman", {"run", "--preset", "fig6", "--estimator", "kalman",
                                     "--duration", "3", "--json", "--log", log.string()});
  EXPECT_EQ(run["stopped_by"], "duration");
  EXPECT_FALSE(run["tripped"].get<bool>());
  SimulationConfig c = Preset("fig6");
  c.controller.estimator = EstimatorKind::kKalman;
  const runlog::Scan s = runlog::ScanFile(log);
  ASSERT_EQ(s.cycles.size(), run["executed"].get<std::size_t>());
  EXPECT_NE(
      nlohmann::json::parse(s.header_json)["scenario"].get<std::string>().find("kind = 'kalman'"),
      std::string::npos)
      << "the log's scenario names its estimator";
  EXPECT_EQ(ReplayDiffers(c, s), 0u) << "of " << s.cycles.size() << " records";
  fs::remove(log);
}

struct Pair {
  nlohmann::json runner, plant;
  int runner_code = -1, plant_code = -1;
  std::string runner_err, plant_err;
};

// `cpdip run` against `cpdip plant serve` on loopback, the runner told not to
// trip on the machine's timing (kUntimed: a VM may stop both processes for
// tens of ms, at SCHED_FIFO too; these tests are of loss and balance, and the
// silence and overrun limits have tests of their own). The stand-in serves
// until it is told to stop: a second after the runner has ended, so that it
// reads the runner's last commands however late the runner started.
Pair RunAgainstServe(const std::vector<std::string>& serve_args, double run_s,
                     const std::string& log = "",
                     const std::vector<std::string>& runner_args = {}) {
  const Proc plant =
      Spawn("serve", Args({"plant", "serve", "--listen", "127.0.0.1:0", "--json"}, serve_args));
  const std::string port = ServedPort(plant);
  std::vector<std::string> ra = Args(
      Args({"run"}, runner_args),
      Args({"--plant", "udp://127.0.0.1:" + port, "--duration", std::to_string(run_s), "--json"},
           kUntimed));
  if (!log.empty()) ra.insert(ra.end(), {"--log", log});
  const Proc runner = Spawn("runner", ra);
  Pair r;
  r.runner_code = Wait(runner);
  std::this_thread::sleep_for(1000ms);
  kill(plant.pid, SIGTERM);
  r.plant_code = Wait(plant);
  r.runner = Json(runner);
  r.plant = Json(plant);
  r.runner_err = Slurp(runner.err);
  r.plant_err = Slurp(plant.err);
  return r;
}

bool Balanced(const nlohmann::json& j) {
  if (j["stopped_by"] != "duration" || j["tripped"] != false || j["armed_at_s"].is_null()) {
    return false;
  }
  for (const char* key : {"th1_deg", "th2_deg"}) {
    if (j["ranges"][key].is_null() || std::abs(j["ranges"][key][0].get<double>()) >= 5.0 ||
        std::abs(j["ranges"][key][1].get<double>()) >= 5.0) {
      return false;
    }
  }
  return true;
}

void ExpectBalanced(const Pair& p) {
  const nlohmann::json& j = p.runner;
  EXPECT_EQ(p.runner_code, 0) << p.runner_err;
  EXPECT_EQ(p.plant_code, 0) << p.plant_err;
  EXPECT_EQ(j["stopped_by"], "duration") << j.dump(1);
  EXPECT_FALSE(j["tripped"].get<bool>()) << j["trip_detail"];
  ASSERT_FALSE(j["armed_at_s"].is_null());
  for (const char* key : {"th1_deg", "th2_deg"}) {
    EXPECT_LT(std::abs(j["ranges"][key][0].get<double>()), 5.0) << key;
    EXPECT_LT(std::abs(j["ranges"][key][1].get<double>()), 5.0) << key;
  }
}

// why a network run that should balance did not, when the machine's timing
// explains it: either process stopped long enough to pass periods over, or
// the plant's watchdog found the runner silent for 20 periods (the drive at
// 0 V meanwhile); empty otherwise (then the test's checks say what is wrong)
std::string TimingExplains(const Pair& p) {
  if (p.runner_code == 0 && p.plant_code == 0 && Balanced(p.runner)) return "";
  const auto count = [](const nlohmann::json& j, const char* key) {
    return j.contains(key) && j[key].is_number() ? j[key].get<std::uint64_t>() : 0;
  };
  const std::uint64_t runner_skipped = count(p.runner, "skipped");
  const std::uint64_t plant_skipped = count(p.plant, "skipped");
  const std::uint64_t watchdog =
      p.plant.contains("watchdog") ? count(p.plant["watchdog"], "trips") : 0;
  if (runner_skipped + plant_skipped + watchdog == 0) return "";
  return fmt::format(
      "not balanced ({}), with {} periods passed over by the runner, {} by the plant, {} "
      "watchdog trips",
      p.runner.value("trip_detail", nlohmann::json()).dump(), runner_skipped, plant_skipped,
      watchdog);
}

template <class Run>
Pair BalancedRun(Run run) {
  Pair p = run();
  if (const std::string why = TimingExplains(p); !why.empty()) {
    Retrying(why);
    p = run();
  }
  return p;
}

// A serial line between the runner and the stand-in: two pseudo-terminal
// pairs, `plant serve --serial` on one's terminal end, `run --plant serial:`
// on the other's, and this thread between their masters as the wire, which
// drops, flips and inserts bytes at the given rates (seeded) and counts
// what it did in each direction.
class SerialWire {
 public:
  struct Damage {
    std::uint64_t bytes = 0, dropped = 0, flipped = 0, inserted = 0;
    /// the runs of damaged frames the receiver must see as bad: frames (of
    /// the sender's, each ending at its zero) with a byte damaged, those
    /// whose delimiter was dropped or flipped counted with the next one
    /// (the receiver sees them as one)
    std::uint64_t damaged_runs = 0;
    std::uint64_t events() const { return dropped + flipped + inserted; }
  };
  SerialWire(double drop, double flip, double insert, std::uint64_t seed)
      : drop_(drop), flip_(flip), insert_(insert), rng_(seed) {
    for (End& e : ends_) {
      std::array<char, 128> name{};
      EXPECT_EQ(openpty(&e.master, &e.slave, name.data(), nullptr, nullptr), 0);
      e.name = name.data();
      termios t{};
      tcgetattr(e.slave, &t);
      cfmakeraw(&t);  // raw before either program opens it: no echo of the other's bytes
      tcsetattr(e.slave, TCSANOW, &t);
      fcntl(e.master, F_SETFL, fcntl(e.master, F_GETFL) | O_NONBLOCK);
      // (not inherited by the programs the test spawns: a master a child
      // held open would keep the line up after UnplugRunner)
      fcntl(e.master, F_SETFD, FD_CLOEXEC);
      fcntl(e.slave, F_SETFD, FD_CLOEXEC);
    }
    thread_ = std::thread([this] { Carry(); });
  }
  ~SerialWire() {
    stop_ = true;
    thread_.join();
    for (End& e : ends_) {
      if (e.master >= 0) close(e.master);
      close(e.slave);
    }
  }
  /// The runner's end pulled out: its master closed, so the runner's reads
  /// of its terminal fail from now on (a USB-CDC board unplugged).
  void UnplugRunner() {
    unplug_ = true;
    while (!unplugged_) std::this_thread::sleep_for(1ms);
  }
  /// From now on the bytes pass unharmed and uncounted (the runner has
  /// stopped reading: what reaches it now is never judged).
  void Freeze() const { frozen_ = true; }
  const std::string& plant_end() const { return ends_[0].name; }
  const std::string& runner_end() const { return ends_[1].name; }
  /// 0: towards the runner (measurements), 1: towards the plant (commands)
  Damage damage(int towards) const {
    std::lock_guard<std::mutex> lock(mutex_);
    return damage_[towards];
  }

 private:
  struct End {
    int master = -1, slave = -1;
    std::string name;
  };
  void Carry() {
    std::array<std::uint8_t, 1024> buf;
    while (!stop_) {
      if (unplug_ && !unplugged_) {
        close(ends_[1].master);
        ends_[1].master = -1;
        unplugged_ = true;
      }
      if (unplugged_) {
        std::this_thread::sleep_for(1ms);
        continue;
      }
      pollfd fds[2] = {{ends_[0].master, POLLIN, 0}, {ends_[1].master, POLLIN, 0}};
      if (poll(fds, 2, 1) <= 0) continue;
      for (int from = 0; from < 2; ++from) {
        if (!(fds[from].revents & POLLIN)) continue;
        const ssize_t n = read(ends_[from].master, buf.data(), buf.size());
        if (n <= 0) continue;
        std::vector<std::uint8_t> out;
        {
          std::lock_guard<std::mutex> lock(mutex_);
          Damage& d = damage_[from == 0 ? 0 : 1];
          bool& run = in_damaged_run_[from == 0 ? 0 : 1];
          for (ssize_t i = 0; i < n; ++i) {
            std::uint8_t b = buf[static_cast<std::size_t>(i)];
            if (frozen_) {
              out.push_back(b);
              continue;
            }
            ++d.bytes;
            const bool delimiter = b == 0;
            bool harmed = false, delimiter_lost = false;
            if (uniform_(rng_) < insert_) {
              out.push_back(static_cast<std::uint8_t>(rng_()));
              ++d.inserted;
              harmed = true;
            }
            if (uniform_(rng_) < drop_) {
              ++d.dropped;
              run = true;  // (a lost delimiter: the run goes on into the next frame)
              continue;
            }
            if (uniform_(rng_) < flip_) {
              b ^= static_cast<std::uint8_t>(1u << (rng_() % 8u));
              ++d.flipped;
              harmed = true;
              delimiter_lost = delimiter;  // a zero no longer
            }
            run = run || harmed;
            out.push_back(b);
            if (delimiter && !delimiter_lost) {
              if (run) ++d.damaged_runs;
              run = false;
            }
          }
        }
        // (a wire is never full here: the other end reads every period)
        if (!out.empty()) (void)!write(ends_[1 - from].master, out.data(), out.size());
      }
    }
  }
  double drop_, flip_, insert_;
  std::mt19937_64 rng_;
  std::uniform_real_distribution<double> uniform_{0.0, 1.0};
  std::array<End, 2> ends_;
  std::array<Damage, 2> damage_{};
  std::array<bool, 2> in_damaged_run_{};
  mutable std::mutex mutex_;
  std::atomic<bool> stop_{false}, unplug_{false}, unplugged_{false};
  mutable std::atomic<bool> frozen_{false};
  std::thread thread_;
};

// `cpdip run` against `cpdip plant serve` over the wire above (kUntimed, as
// RunAgainstServe); `runner_more` and `plant_more` go on each one's line
Pair RunOverSerial(const SerialWire& wire, double run_s,
                   const std::vector<std::string>& runner_more = {},
                   const std::vector<std::string>& plant_more = {}) {
  const Proc plant =
      Spawn("serve_serial",
            Args({"plant", "serve", "--serial", wire.plant_end(), "--baud", "921600", "--json"},
                 plant_more));
  // (the stand-in is ready once it has said so; the runner's first commands
  // would otherwise reach a line no one reads yet, which is harmless)
  for (int i = 0; i < 24000 && Slurp(plant.err).find(" baud\n") == std::string::npos; ++i) {
    if (Exited(plant)) break;
    std::this_thread::sleep_for(5ms);
  }
  const Proc runner = Spawn(
      "runner_serial", Args(Args({"run", "--plant", "serial:" + wire.runner_end() + "?baud=921600",
                                  "--duration", std::to_string(run_s), "--json"},
                                 kUntimed),
                            runner_more));
  Pair r;
  r.runner_code = Wait(runner);
  wire.Freeze();
  std::this_thread::sleep_for(1000ms);
  kill(plant.pid, SIGTERM);
  r.plant_code = Wait(plant);
  r.runner = Json(runner);
  r.plant = Json(plant);
  r.runner_err = Slurp(runner.err);
  r.plant_err = Slurp(plant.err);
  return r;
}

// what each end of a serial run counted as bad frames (cut short or too
// long by its deframer, or failing the protocol's checks), printed beside
// what the wire did
struct SerialLosses {
  std::uint64_t runner = 0, plant = 0;
};
SerialLosses CountedLosses(const Pair& p, const SerialWire& wire) {
  const auto n = [](const nlohmann::json& j, const char* key) {
    return j[key].get<std::uint64_t>();
  };
  SerialLosses l;
  l.runner = n(p.runner["packets"], "framing_errors") + n(p.runner["packets"], "rejected");
  l.plant = n(p.plant["link"], "framing_errors") + n(p.plant["commands"], "rejected");
  const SerialWire::Damage to_runner = wire.damage(0), to_plant = wire.damage(1);
  std::cout << "[ NOTE     ] towards the runner " << to_runner.bytes << " bytes, "
            << to_runner.events() << " damaged in " << to_runner.damaged_runs << " runs of frames, "
            << l.runner << " frames counted bad; towards the plant " << to_plant.bytes << " bytes, "
            << to_plant.events() << " damaged in " << to_plant.damaged_runs << " runs, " << l.plant
            << " counted bad\n"
            << p.runner["packets"].dump() << "\n"
            << p.plant["link"].dump() << "\n"
            << "measurement_age_us " << p.runner["measurement_age_us"].dump() << "\n";
  return l;
}

// The protocol over a serial line (docs/protocol.md, "Over a serial line"),
// end to end through the program: fig6 balances over a wire that damages
// about one byte in 700 each way; each damaged frame is dropped and counted
// by the end it reached (cut short or too long by its deframer, or failing
// its checks), no more than two frames per damage (a lost or an inserted
// zero spoils the frames on both sides of it) and at least one frame per
// direction that saw damage
TEST(CliRun, ASerialLineCarriesTheLoopAndCountsEveryDamagedFrame) {
  std::optional<SerialWire> wire;
  const Pair p = BalancedRun([&] {
    wire.reset();
    wire.emplace(5e-4, 5e-4, 5e-4, 42);
    return RunOverSerial(*wire, 4.0);
  });
  ExpectBalanced(p);
  ASSERT_TRUE(p.plant.contains("link")) << p.plant.dump();
  EXPECT_EQ(p.plant["link"]["baud"], 921600);
  const SerialWire::Damage to_runner = wire->damage(0), to_plant = wire->damage(1);
  const auto [runner_lost, plant_lost] = CountedLosses(p, *wire);
  // (4 s at 1 kHz: some 200 000 bytes towards the runner, 136 000 back,
  // so damage each way is all but certain; the checks hold either way)
  EXPECT_LE(runner_lost, 2 * to_runner.events());
  EXPECT_LE(plant_lost, 2 * to_plant.events());
  if (to_runner.events() > 0) {
    EXPECT_GE(runner_lost, 1u);
  }
  if (to_plant.events() > 0) {
    EXPECT_GE(plant_lost, 1u);
  }
  EXPECT_EQ(p.runner["packets"]["link_failures"].get<std::uint64_t>(), 0u);
  EXPECT_EQ(p.plant["link"]["link_failures"].get<std::uint64_t>(), 0u);
}

// The serial line's target (docs/protocol.md, "Over a serial line"): fig6
// balances for 30 s over a wire that drops 1% of the bytes and flips a bit
// in another 1%, each way. About 64% of the 50-byte measurement frames and
// half the 34-byte command frames are spoiled (0.98^50, 0.98^34), so:
//  - the runner's stale limit is 0.2 s instead of 10 periods: the chance of
//    11 measurements lost in a row is 0.64^11 = 0.7% a period, which the
//    default would trip on within a second; 200 in a row is 1e-39;
//  - the stand-in's watchdog is 200 periods instead of 20, for the same
//    reason: 20 commands lost in a row is 0.51^20 = 1.4e-6 a period, a few
//    percent over 30 000 periods;
// and the loop runs on the estimator's prediction between the
// measurements that get through. Every damaged frame is counted by the end
// it reached, as in the test above. Release only: the sanitizer build runs
// the same code in the test above (4 s, fewer faults).
TEST(CliRun, FigSixBalancesThirtySecondsOverASerialLineWithOnePercentOfItsBytesDroppedAndFlipped) {
#ifdef CPDIP_SANITIZED
  GTEST_SKIP() << "the 4 s serial test above covers this code under the sanitizers";
#endif
  const fs::path scenario = Temp("cpdip_rt_serial_lossy.toml");
  {
    const Proc p = Spawn("scenario_fig6", {"scenario", "--preset", "fig6", "--plain"});
    ASSERT_EQ(Wait(p), 0) << Slurp(p.err);
    std::string text = Slurp(p.out);
    const std::string section = "[supervisor]\n";
    const std::size_t at = text.find(section);
    ASSERT_NE(at, std::string::npos) << text;
    text.insert(at + section.size(), "stale_after = 0.2\n");
    std::ofstream(scenario) << text;
  }
  std::optional<SerialWire> wire;
  const Pair p = BalancedRun([&] {
    wire.reset();
    wire.emplace(0.01, 0.01, 0.0, 7);
    return RunOverSerial(*wire, 30.0, {scenario.string()}, {"--watchdog", "200"});
  });
  ExpectBalanced(p);
  const SerialWire::Damage to_runner = wire->damage(0), to_plant = wire->damage(1);
  const auto [runner_lost, plant_lost] = CountedLosses(p, *wire);
  // (30 s: some 1.5 MB towards the runner, 1 MB back; 1% of each is
  // damage by the thousand)
  ASSERT_GT(to_runner.events(), 1000u);
  ASSERT_GT(to_plant.events(), 1000u);
  // every run of damaged frames (frames run together where a delimiter was
  // lost) reaches its receiver as at least one bad frame, and is counted
  // there: a CRC-32 misses no error of 3 bits or fewer in a frame this
  // short, and a byte dropped changes the size. Towards the runner, up to 4
  // runs may go uncounted: those on the wire when it stopped reading, and
  // the stand-in's opening zero, flushed when the runner opened its end.
  // Each damage spoils at most the two frames it splits or joins.
  EXPECT_GE(runner_lost + 4, to_runner.damaged_runs);
  EXPECT_GE(plant_lost, to_plant.damaged_runs);
  EXPECT_LE(runner_lost, 2 * to_runner.events());
  EXPECT_LE(plant_lost, 2 * to_plant.events());
  EXPECT_EQ(p.runner["packets"]["link_failures"].get<std::uint64_t>(), 0u);
  EXPECT_EQ(p.plant["link"]["link_failures"].get<std::uint64_t>(), 0u);
  fs::remove(scenario);
}

// A serial line unplugged mid-run (the runner's end gone): its reads fail
// and are counted, the plant is silent, and the runner trips at its silence
// limit as it does when a UDP plant dies (100 periods here: the default 20
// would let a loaded machine's own stalls trip it first)
TEST(CliRun, ASerialLineUnpluggedMidRunTripsTheRunnerAsASilentPlant) {
  const fs::path log = Temp("cpdip_rt_unplugged.log");
  for (int attempt = 0; attempt < 2; ++attempt) {
    SerialWire wire(0.0, 0.0, 0.0, 1);
    const Proc plant =
        Spawn("serve_unplug", {"plant", "serve", "--serial", wire.plant_end(), "--json"});
    for (int i = 0; i < 24000 && Slurp(plant.err).find(" baud\n") == std::string::npos; ++i) {
      if (Exited(plant)) break;
      std::this_thread::sleep_for(5ms);
    }
    fs::remove(log);
    const Proc runner =
        Spawn("runner_unplug", {"run", "--plant", "serial:" + wire.runner_end(), "--duration", "30",
                                "--max-overruns", "1000000000", "--silence-limit", "100", "--log",
                                log.string(), "--json"});
    const bool armed = WaitForLog(runner, log, ArmedFor(200));
    if (armed) wire.UnplugRunner();
    const int code = Wait(runner);
    kill(plant.pid, SIGTERM);
    Wait(plant);
    const nlohmann::json j = Json(runner);
    if (!armed && attempt == 0) {
      Retrying("the run ended before it had run armed for 200 periods: " + j.dump());
      continue;
    }
    ASSERT_TRUE(armed) << Slurp(runner.err);
    EXPECT_EQ(code, 5) << Slurp(runner.err);
    EXPECT_EQ(j["trip_reason"], "plant_silent") << j.dump();
    EXPECT_GE(j["packets"]["link_failures"].get<std::uint64_t>(), 1u) << j["packets"].dump();
    break;
  }
  fs::remove(log);
}

// the runner on a serial line that is not one, or too slow: exit 2, said
TEST(CliRun, ASerialPlantThatCannotCarryTheLoopIsRefused) {
  for (const auto& [plant, want] : std::vector<std::pair<std::string, std::string>>{
           {"serial:/dev/null", "it is not a terminal"},
           {"serial:/nonexistent/tty0", "No such file or directory"},
           {"serial:/dev/null?baud=115200", "at least 500000 baud"},
           {"serial:/dev/null?baud=1234", "1234 baud is not a rate this host can set"}}) {
    const Proc r = Spawn("runner_bad_serial", {"run", "--plant", plant, "--duration", "1"});
    EXPECT_EQ(Wait(r), 2) << plant;
    EXPECT_NE(Slurp(r.err).find(want), std::string::npos) << plant << ": " << Slurp(r.err);
  }
  const Proc s = Spawn("serve_bad_serial", {"plant", "serve", "--serial", "/dev/null"});
  EXPECT_EQ(Wait(s), 2);
  EXPECT_NE(Slurp(s.err).find("it is not a terminal"), std::string::npos) << Slurp(s.err);
}

TEST(CliRun, ANetworkPlantBalancesAndAtTenPercentLossTheCountsAddUp) {
  const fs::path log = Temp("cpdip_rt_clean.log");
  const Pair clean = BalancedRun([&] { return RunAgainstServe({}, 4.0, log.string()); });
  ExpectBalanced(clean);
  // the fig6 switch-on state is within the 5 deg window: armed at the first
  // measurement 100 ms or more after the first one (the hold counts the
  // deadlines' time, so a period passed over counts in it)
  const runlog::Scan s = runlog::ScanFile(log);
  std::optional<std::uint64_t> first, due;
  for (const auto& c : s.cycles) {
    if (!(c.flags & runlog::kCycleFresh)) continue;
    if (!first) first = c.cycle;
    if (!due && c.cycle >= *first + 100) due = c.cycle;
  }
  ASSERT_TRUE(first && due);
  const auto arm = std::find_if(s.events.begin(), s.events.end(),
                                [](const auto& e) { return e.kind == runlog::EventKind::kArm; });
  ASSERT_NE(arm, s.events.end());
  EXPECT_EQ(arm->cycle, *due) << "first measurement in cycle " << *first;
  // (the cycle's time k Ts, exact to rounding)
  EXPECT_NEAR(clean.runner["armed_at_s"].get<double>(), static_cast<double>(*due) * 1e-3, 1e-9);
  EXPECT_EQ(clean.runner["packets"]["rejected"], 0);
  // every command the runner sent reached the plant (loopback loses nothing)
  EXPECT_EQ(clean.runner["packets"]["sent"], clean.plant["commands"]["received"]);
  fs::remove(log);

  const Pair lossy = BalancedRun([] {
    return RunAgainstServe({"--loss", "0.1", "--seed", "3"}, 4.0);
  });
  ExpectBalanced(lossy);
  const auto& rp = lossy.runner["packets"];
  const auto& pc = lossy.plant["commands"];
  // commands: each the runner sent was received or dropped by the 10% fault
  EXPECT_EQ(rp["sent"].get<std::uint64_t>(), pc["received"].get<std::uint64_t>() +
                                                 pc["dropped"].get<std::uint64_t>() +
                                                 pc["rejected"].get<std::uint64_t>());
  const double n = static_cast<double>(rp["sent"].get<std::uint64_t>());
  // binomial: 10% +- 4 sigma, sigma = sqrt(0.1 * 0.9 / n)
  const double four_sigma = 4.0 * std::sqrt(0.09 / n);
  EXPECT_NEAR(pc["dropped"].get<double>() / n, 0.1, four_sigma);
  // a command lost is a period the drive held the one before (or the one
  // after came in the same period): about as many held as lost, not none
  EXPECT_GT(pc["held"].get<std::uint64_t>(), 0u);
  EXPECT_LE(pc["held"].get<std::uint64_t>(), pc["received"].get<std::uint64_t>());
  // measurements: of the sequence numbers the runner saw go by, received plus
  // lost is all of them, and about 10% were lost
  const double got = rp["received"].get<double>(), lost = rp["lost_measurements"].get<double>();
  EXPECT_NEAR(lost / (got + lost), 0.1, 4.0 * std::sqrt(0.09 / (got + lost)));
  EXPECT_LE(got + lost, lossy.plant["measurements"]["sent"].get<double>() +
                            lossy.plant["measurements"]["dropped"].get<double>());
  EXPECT_GT(lossy.runner["predicted"].get<int>(), 0);  // the silences were bridged
}

TEST(CliRun, DuplicatedAndReorderedMeasurementsAreCountedAndChangeNothing) {
  // every measurement sent twice with probability 0.2, and each held back by
  // up to 2 ms (two periods): copies are rejected, overtaken ones are late
  const Pair p = BalancedRun([] {
    return RunAgainstServe({"--duplicate", "0.2", "--jitter-ms", "2", "--seed", "5"}, 3.0);
  });
  ExpectBalanced(p);
  const auto& rp = p.runner["packets"];
  const double got = rp["received"].get<double>();
  // binomial: the copies are 20% +- 4 sigma of what the runner received
  EXPECT_NEAR(rp["rejected"].get<double>() / got, 0.2, 4.0 * std::sqrt(0.16 / got));
  EXPECT_GT(rp["late"].get<double>(), 0.0);
  // loopback loses nothing and late is not lost: only what was still held
  // back when the run ended (at most the 2 ms of jitter: two measurements)
  EXPECT_LE(rp["lost_measurements"].get<int>(), 2);
}

// A run against the stand-in where a fault comes once the run is armed: the
// run's log shows it 200 periods past its arming, and the runner still
// running, before `fault` is delivered. When it does not get there, `why`
// says why, and `timing` whether the machine's timing explains it (a trip on
// a silent plant or on overruns, periods passed over, or a start slower than
// 60 s): then the test runs it once more.
struct Faulted {
  Proc plant, runner;
  bool delivered = false, timing = false;
  std::string why;
};

template <class Fault>
Faulted RunThenFault(const std::vector<std::string>& runner_args, const fs::path& log, Fault fault,
                     const std::vector<std::string>& plant_args = {},
                     std::uint64_t armed_periods = 200) {
  Faulted f;
  fs::remove(log);  // (an earlier attempt's must not be read as this one's)
  f.plant =
      Spawn("serve", Args({"plant", "serve", "--listen", "127.0.0.1:0", "--json"}, plant_args));
  const std::string port = ServedPort(f.plant);
  f.runner = Spawn(
      "runner", Args({"run", "--plant", "udp://127.0.0.1:" + port, "--json", "--log", log.string()},
                     runner_args));
  // 200 periods armed: the links released and balanced, the loop steady
  if (WaitForLog(f.runner, log, ArmedFor(armed_periods))) {
    fault(f);
    f.delivered = true;
    return f;
  }
  if (Exited(f.runner)) {
    const nlohmann::json j = nlohmann::json::parse(Slurp(f.runner.out), nullptr, false);
    const bool timed_trip =
        !j.is_discarded() && (j["trip_reason"] == "plant_silent" || j["trip_reason"] == "overrun" ||
                              j.value("skipped", 0) > 0);
    f.timing = timed_trip;
    f.why = fmt::format("the runner ended before it had run {} armed periods: ", armed_periods) +
            Slurp(f.runner.out) + Slurp(f.runner.err);
  } else {
    f.timing = true;
    f.why = fmt::format("the runner was not {} periods armed within 60 s", armed_periods);
  }
  kill(f.runner.pid, SIGKILL);
  kill(f.plant.pid, SIGKILL);
  Wait(f.runner);
  Wait(f.plant);
  return f;
}

template <class Fault>
Faulted RunThenFaultRetried(const std::vector<std::string>& runner_args, const fs::path& log,
                            Fault fault, const std::vector<std::string>& plant_args = {},
                            std::uint64_t armed_periods = 200) {
  Faulted f = RunThenFault(runner_args, log, fault, plant_args, armed_periods);
  if (!f.delivered && f.timing) {
    Retrying(f.why);
    f = RunThenFault(runner_args, log, fault, plant_args, armed_periods);
  }
  return f;
}

// ------------------------------------------------------------ the swing-up

// the index of a log's last record with a fresh measurement (0: none)
std::size_t LastFresh(const runlog::Scan& s) {
  std::size_t at = 0;
  for (std::size_t i = 0; i < s.cycles.size(); ++i) {
    if (s.cycles[i].flags & runlog::kCycleFresh) at = i;
  }
  return at;
}

// `cpdip run --preset swingup` against `cpdip plant serve --preset swingup`:
// the stand-in holds the links hanging until the first armed command, the
// runner arms on them at rest there (--arm auto, a network plant's default),
// swings them up in 4 s and balances them to the end (9 s: T + 5 s). `swung`:
// the log's last estimate within 2 deg of upright, th1 having passed 170 deg.
struct Swing {
  Pair pair;
  bool swung = false;
  std::string detail;
};

// the runner on `scenario` (the swing-up preset unless given)
Swing SwingAgainstServe(const std::vector<std::string>& serve_args, const fs::path& log,
                        const std::vector<std::string>& scenario) {
  fs::remove(log);
  const Proc plant = Spawn(
      "serve", Args({"plant", "serve", "--preset", "swingup", "--listen", "127.0.0.1:0", "--json"},
                    serve_args));
  const std::string port = ServedPort(plant);
  const Proc runner =
      Spawn("runner",
            Args(Args(Args({"run"}, scenario), {"--plant", "udp://127.0.0.1:" + port, "--duration",
                                                "9", "--json", "--log", log.string()}),
                 kUntimed));
  Swing s;
  s.pair.runner_code = Wait(runner);
  std::this_thread::sleep_for(1000ms);
  kill(plant.pid, SIGTERM);
  s.pair.plant_code = Wait(plant);
  s.pair.runner = Json(runner);
  s.pair.plant = Json(plant);
  s.pair.runner_err = Slurp(runner.err);
  s.pair.plant_err = Slurp(plant.err);
  const runlog::Scan scan = runlog::ScanFile(log);
  double top = 0.0;
  for (const auto& c : scan.cycles) top = std::max(top, c.estimate[1] * kDegPerRad);
  if (!scan.cycles.empty()) {
    const auto& last = scan.cycles.back();
    const double th1 = last.estimate[1] * kDegPerRad;
    const double th12 = (last.estimate[1] + last.estimate[2]) * kDegPerRad;
    s.swung = s.pair.runner_code == 0 && top > 170.0 && std::abs(th1) < 2.0 &&
              std::abs(th12) < 2.0 && s.pair.runner["stopped_by"] == "duration";
    s.detail = fmt::format(
        "th1 reached {:.1f} deg; at the end th1 {:.2f} deg, th1 + th2 {:.2f} "
        "deg; runner: {}; the stand-in: {}",
        top, th1, th12, s.pair.runner.dump(), s.pair.plant.dump());
  }
  return s;
}

// a swing that failed on the machine's timing alone (periods passed over,
// the plant's watchdog, commands held over a period) is run once more,
// saying so
Swing SwungRun(const std::vector<std::string>& serve_args, const fs::path& log,
               const std::vector<std::string>& scenario = {"--preset", "swingup"}) {
  Swing s = SwingAgainstServe(serve_args, log, scenario);
  if (!s.swung) {
    const auto count = [](const nlohmann::json& j, const char* key) {
      return j.contains(key) && j[key].is_number() ? j[key].get<std::uint64_t>() : 0;
    };
    // without a loss fault, a period the runner bridged by prediction is a
    // measurement that came after its deadline: the machine's timing too;
    // so is a command that reached the stand-in after its period (held over
    // it, "commands.held": the drive a period late, a swing on a rig 5% off
    // thrown out of its plan's reach)
    const bool lossless =
        std::find(serve_args.begin(), serve_args.end(), "--loss") == serve_args.end();
    const std::uint64_t stalls =
        count(s.pair.runner, "skipped") + count(s.pair.plant, "skipped") +
        (s.pair.plant.contains("watchdog") ? count(s.pair.plant["watchdog"], "trips") : 0) +
        (s.pair.plant.contains("commands") ? count(s.pair.plant["commands"], "held") : 0) +
        (lossless ? count(s.pair.runner, "predicted") : 0);
    if (stalls > 0) {
      Retrying(
          fmt::format("the swing-up did not end balanced ({}), with {} periods passed over, "
                      "watchdog trips, commands held or late measurements",
                      s.detail, stalls));
      s = SwingAgainstServe(serve_args, log, scenario);
    }
  }
  return s;
}

TEST(CliRun, ASwingUpFromHangingOverTheNetworkBalancesAlsoAtOnePercentLoss) {
  const fs::path log = Temp("cpdip_rt_swing.log");
  const Swing clean = SwungRun({}, log);
  EXPECT_TRUE(clean.swung) << clean.detail << clean.pair.runner_err << clean.pair.plant_err;
  EXPECT_FALSE(clean.pair.runner["tripped"].get<bool>()) << clean.detail;
  // armed on the links at rest, hanging: 100 ms after the first measurement
  ASSERT_FALSE(clean.pair.runner["armed_at_s"].is_null()) << clean.detail;
  const double armed = clean.pair.runner["armed_at_s"].get<double>();
  EXPECT_LT(armed, 1.0);
  // caught at the plan's end, T / Ts periods after the arming (the schedule
  // follows the clock: skipped periods move it on)
  const auto& sw = clean.pair.runner["swingup"];
  ASSERT_TRUE(sw.is_object()) << clean.detail;
  EXPECT_NEAR(sw["caught_at_s"].get<double>(), armed + swingup::SwingupSpec{}.duration_s, 1.5e-3)
      << clean.detail;
  // the estimate stayed near the plan: a tenth of the supervisor's bounds'
  // room is what the simulated chain needs (0.02 rad); 0.25 rad is half the bound
  EXPECT_LT(sw["tracking_error_max"]["th1_rad"].get<double>(), 0.25) << clean.detail;
  EXPECT_LT(sw["tracking_error_max"]["th2_rad"].get<double>(), 0.25) << clean.detail;
  // whether it swung up, said by the run itself: the last estimate is the
  // log's last record's, and balanced is the criterion on it
  const runlog::Scan scan = runlog::ScanFile(log);
  ASSERT_FALSE(scan.cycles.empty());
  const auto& last = scan.cycles.back();
  const auto& fe = sw["final_estimate"];
  EXPECT_NEAR(fe["th1_deg"].get<double>(), last.estimate[1] * kDegPerRad, 1e-9);
  EXPECT_NEAR(fe["x_m"].get<double>(), last.estimate[0], 1e-12);
  const bool within = std::abs(last.estimate[1]) * kDegPerRad < 1.0 &&
                      std::abs(last.estimate[1] + last.estimate[2]) * kDegPerRad < 1.0 &&
                      std::abs(last.estimate[0]) < 0.05;
  EXPECT_EQ(sw["balanced"].get<bool>(), within) << clean.detail;
  const std::string text = docs::RunText(clean.pair.runner);
  EXPECT_NE(text.find(fmt::format("swing-up: caught at {:.3f} s", sw["caught_at_s"].get<double>())),
            std::string::npos)
      << text;
  EXPECT_NE(text.find(within ? ": balanced\n" : ": NOT balanced\n"), std::string::npos) << text;
  const Swing lossy = SwungRun({"--loss", "0.01", "--seed", "7"}, log);
  EXPECT_TRUE(lossy.swung) << lossy.detail << lossy.pair.runner_err;
  EXPECT_GT(lossy.pair.runner["predicted"].get<int>(), 0);  // the lost ones were bridged
  fs::remove(log);
}

TEST(CliRun, APlantSilentMidSwingTripsTheRunnerAtItsSilenceLimitWithZeroVolts) {
  const fs::path log = Temp("cpdip_rt_swing_silent.log");
  const std::vector<std::string> args = {"--preset",       "swingup",    "--duration",      "30",
                                         "--max-overruns", "1000000000", "--silence-limit", "50"};
  const auto kill_plant = [](Faulted& f) {
    kill(f.plant.pid, SIGKILL);
    Wait(f.plant);
  };
  // killed 2000 periods (2 s) into the 4 s swing
  const Faulted f = RunThenFaultRetried(args, log, kill_plant, {"--preset", "swingup"}, 2000);
  ASSERT_TRUE(f.delivered) << f.why;
  ASSERT_EQ(Wait(f.runner), 5) << Slurp(f.runner.err);
  const nlohmann::json j = Json(f.runner);
  EXPECT_EQ(j["trip_reason"], "plant_silent") << j.dump();
  const runlog::Scan s = runlog::ScanFile(log);
  ASSERT_GE(s.cycles.size(), 2u);
  const std::size_t fresh_at = LastFresh(s);
  const std::uint64_t last_fresh = s.cycles[fresh_at].cycle;
  // mid-swing: the last measurement came within the plan's T / Ts periods
  const auto arm = std::find_if(s.events.begin(), s.events.end(),
                                [](const auto& e) { return e.kind == runlog::EventKind::kArm; });
  ASSERT_NE(arm, s.events.end());
  EXPECT_GE(last_fresh, arm->cycle + 2000);
  EXPECT_LT(last_fresh, arm->cycle + 5000);
  // tripped in the first period past the limit, bridged until then, 0 V
  EXPECT_GE(s.cycles.back().cycle - last_fresh, 51u);
  EXPECT_LE(s.cycles[s.cycles.size() - 2].cycle - last_fresh, 50u);
  for (std::size_t i = fresh_at + 1; i < s.cycles.size(); ++i) {
    EXPECT_TRUE(s.cycles[i].flags & runlog::kCyclePredicted) << i;
  }
  EXPECT_EQ(s.cycles.back().u_v, 0.0);
  fs::remove(log);
}

TEST(CliRun, AKilledPlantTripsTheRunnerAtItsSilenceLimit) {
  // the silence limit this test is of: 100 periods (the default is 20; a
  // larger one keeps a loaded machine's own stalls from tripping it first)
  const fs::path log = Temp("cpdip_rt_silent.log");
  const std::vector<std::string> args = {"--duration",      "30", "--max-overruns", "1000000000",
                                         "--silence-limit", "100"};
  const auto kill_plant = [](Faulted& f) {
    kill(f.plant.pid, SIGKILL);
    Wait(f.plant);
  };
  const Faulted f = RunThenFaultRetried(args, log, kill_plant);
  ASSERT_TRUE(f.delivered) << f.why;
  ASSERT_EQ(Wait(f.runner), 5) << Slurp(f.runner.err);
  const nlohmann::json j = Json(f.runner);
  EXPECT_EQ(j["trip_reason"], "plant_silent");
  EXPECT_EQ(j["stopped_by"], "trip");
  // in the log: the trip came in the first period more than 100 periods after
  // the last measurement (periods an overrun passed over count: silence is
  // time), and the silence was bridged by the prediction until then
  const runlog::Scan s = runlog::ScanFile(log);
  ASSERT_GE(s.cycles.size(), 2u);
  const std::size_t fresh_at = LastFresh(s);
  const std::uint64_t last_fresh = s.cycles[fresh_at].cycle;
  ASSERT_LT(fresh_at + 1, s.cycles.size());
  EXPECT_GE(s.cycles.back().cycle - last_fresh, 101u);
  EXPECT_LE(s.cycles[s.cycles.size() - 2].cycle - last_fresh, 100u);
  for (std::size_t i = fresh_at + 1; i < s.cycles.size(); ++i) {
    EXPECT_TRUE(s.cycles[i].flags & runlog::kCyclePredicted) << i;  // bridged, then tripped
  }
  EXPECT_EQ(s.cycles.back().u_v, 0.0);
  fs::remove(log);
}

TEST(CliRun, AKilledRunnerLeavesThePlantsWatchdogToZeroTheDrive) {
  const fs::path log = Temp("cpdip_rt_killed.log");
  const std::vector<std::string> args = Args({"--duration", "30"}, kUntimed);
  const auto kill_runner = [](Faulted& f) {
    kill(f.runner.pid, SIGKILL);
    EXPECT_EQ(Wait(f.runner), 128 + SIGKILL);
    // a second for the plant's 20 periods, then its summary
    std::this_thread::sleep_for(1000ms);
    kill(f.plant.pid, SIGTERM);
  };
  const Faulted f = RunThenFaultRetried(args, log, kill_runner);
  ASSERT_TRUE(f.delivered) << f.why;
  ASSERT_EQ(Wait(f.plant), 0) << Slurp(f.plant.err);
  const nlohmann::json j = Json(f.plant);
  const nlohmann::json& w = j["watchdog"];
  ASSERT_GE(w["trips"].get<int>(), 1) << j.dump(1);
  // the last trip is the kill's (the runner sent armed commands until it was
  // killed, and nothing came after): 0 V in the 20th period without a
  // command, or, when the stand-in was itself held up past it (it passes
  // missed periods over, as a rig's time does not wait), in the first period
  // it ran after (times are k Ts on the plant's clock: exact to rounding)
  ASSERT_FALSE(w["last_trip"].is_null()) << j.dump(1);
  const double quiet_s =
      w["last_trip"]["at_s"].get<double>() - w["last_trip"]["last_command_at_s"].get<double>();
  EXPECT_GE(quiet_s, 0.020 - 1e-9);
  EXPECT_LE(quiet_s, (20.0 + j["skipped"].get<double>()) * 1e-3 + 1e-9) << j.dump(1);
  fs::remove(log);
}

// the last cycle a live log holds, read the way `cpdip log check` reads it
std::uint64_t LastCycle(const fs::path& log) {
  const runlog::Scan s = runlog::ScanBytes(ReadBytes(log));
  return s.cycles.empty() ? 0 : s.cycles.back().cycle;
}

TEST(CliRun, SigkillLosesAtMostTheLastFlushAndRecoverKeepsTheRest) {
  const fs::path log = Temp("cpdip_rt_kill.log");
  const fs::path kept = Temp("cpdip_rt_kept.log");
  fs::remove(log);
  const Proc runner =
      Spawn("runner", Args({"run", "--duration", "30", "--log", log.string()}, kUntimed));
  // the log on disk while the loop runs: it grows (the writer flushes as the
  // run goes, not only at its end) ...
  ASSERT_TRUE(WaitForLog(runner, log, [](const runlog::Scan& s) { return !s.cycles.empty(); }))
      << Slurp(runner.err);
  const std::uint64_t before = LastCycle(log);
  ASSERT_TRUE(WaitForLog(runner, log, [before](const runlog::Scan& s) {
    return !s.cycles.empty() && s.cycles.back().cycle > before + 200;
  })) << Slurp(runner.err);
  // ... and what was on disk when the process was killed stays there: the
  // kill loses at most what the writer had not flushed yet
  const std::uint64_t on_disk = LastCycle(log);
  ASSERT_FALSE(Exited(runner)) << Slurp(runner.err);
  kill(runner.pid, SIGKILL);
  EXPECT_EQ(Wait(runner), 128 + SIGKILL);
  const runlog::Scan s = runlog::ScanFile(log);
  // a torn tail or none; nothing damaged inside
  if (s.first_damaged_byte) {
    EXPECT_TRUE(s.torn_tail) << s.damage;
  }
  const runlog::Scan r = runlog::Recover(log, kept);
  const runlog::Scan k = runlog::ScanFile(kept);
  EXPECT_FALSE(k.first_damaged_byte.has_value());
  EXPECT_EQ(k.cycles.size(), s.cycles.size());
  ASSERT_FALSE(k.cycles.empty());
  EXPECT_GE(k.cycles.back().cycle, on_disk);
  EXPECT_TRUE(k.sequence_gaps.empty());
  fs::remove(log);
  fs::remove(kept);
}

TEST(CliRun, SigtermLosesNothingAndTheLastCommandIsZero) {
  const fs::path log = Temp("cpdip_rt_term.log");
  fs::remove(log);
  const Proc runner =
      Spawn("runner", Args({"run", "--duration", "30", "--json", "--log", log.string()}, kUntimed));
  // the signal once the loop has driven 500 periods (its handlers are set
  // before the log is opened)
  ASSERT_TRUE(WaitForLog(runner, log, [](const runlog::Scan& s) {
    return !s.cycles.empty() && s.cycles.back().cycle >= 500;
  })) << Slurp(runner.err);
  ASSERT_FALSE(Exited(runner)) << Slurp(runner.err);
  kill(runner.pid, SIGTERM);
  ASSERT_EQ(Wait(runner), 0) << Slurp(runner.err);
  const nlohmann::json j = Json(runner);
  EXPECT_EQ(j["stopped_by"], "signal");
  const runlog::Scan s = runlog::ScanFile(log);
  EXPECT_FALSE(s.first_damaged_byte.has_value()) << s.damage;
  EXPECT_TRUE(s.sequence_gaps.empty());
  // every period the loop ran is in the log, the last with 0 V written
  EXPECT_EQ(s.cycles.size(), j["executed"].get<std::size_t>());
  EXPECT_EQ(s.records, j["log"]["records"].get<std::uint64_t>());
  ASSERT_FALSE(s.cycles.empty());
  EXPECT_EQ(s.cycles.back().u_v, 0.0);
  EXPECT_NE(s.cycles[s.cycles.size() / 2].u_v, 0.0);  // it was driving before
  fs::remove(log);
}

struct Ran {
  int code;
  std::string out, err;
};
Ran RunCli(const std::vector<std::string>& args) {
  const Proc p = Spawn("cli", args);
  const int code = Wait(p);
  return {code, Slurp(p.out), Slurp(p.err)};
}

TEST(CliRun, BadInputIsRefusedWithTheOptionAndTheValue) {
  const struct {
    std::vector<std::string> args;
    std::string says;
  } cases[] = {
      {{"run", "--plant", "tcp://x:1"}, "--plant tcp://x:1: expected sim or udp://HOST:PORT"},
      {{"run", "--plant", "udp://127.0.0.1"}, "no port"},
      {{"run", "--plant", "udp://127.0.0.1:70000"}, "the port must be 0 to 65535"},
      {{"run", "--arm", "maybe"}, "--arm maybe: expected immediate or auto"},
      {{"run", "--max-overruns", "0"}, "--max-overruns 0: expected at least 1"},
      {{"run", "--silence-limit", "-1"}, "--silence-limit -1"},
      {{"run", "--duration", "-1"}, "--duration -1"},
      {{"run", "--priority", "120"}, "--priority 120: expected 0 (SCHED_OTHER) to 99"},
      {{"run", "--cpu", "4096"}, "--cpu 4096: not a core this process may use"},
      {{"run", "--log", "/nonexistent-dir/run.log", "--duration", "0.01"}, "cannot create"},
      {{"plant", "serve", "--loss", "1.5"}, "--loss 1.5: expected a probability from 0 to 1"},
      {{"plant", "serve", "--delay-ms", "-3"}, "--delay-ms -3"},
      {{"plant", "serve", "--listen", "localhost"}, "no port"},
      {{"plant", "serve", "--watchdog", "0"}, "watchdog 0 periods"},
      {{"rt-check", "--seconds", "0.1"}, "--seconds 0.1: expected 0.5 to 3600"},
      {{"log", "check", "/nonexistent.log"}, "cannot read"},
  };
  for (const auto& c : cases) {
    const Ran r = RunCli(c.args);
    std::string line;
    for (const auto& a : c.args) line += a + " ";
    EXPECT_EQ(r.code, 2) << line << "\n" << r.err;
    EXPECT_NE(r.err.find(c.says), std::string::npos) << line << "\nstderr: " << r.err;
    EXPECT_TRUE(r.out.empty()) << line;
  }
  // a file that is not a log, and a damaged one (exit 1, what and where)
  const fs::path junk = Temp("cpdip_rt_junk.log");
  std::ofstream(junk) << "not a log\n";
  Ran r = RunCli({"log", "check", junk.string()});
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("not a cpdip log"), std::string::npos) << r.err;
  const fs::path log = Temp("cpdip_rt_short.log");
  ASSERT_EQ(RunCli(Args({"run", "--duration", "0.05", "--log", log.string()}, kUntimed)).code, 0);
  fs::resize_file(log, fs::file_size(log) - 7);
  r = RunCli({"log", "check", log.string(), "--json"});
  EXPECT_EQ(r.code, 1) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_FALSE(j["whole"].get<bool>());
  EXPECT_TRUE(j["torn_tail"].get<bool>());
  EXPECT_EQ(j["header"]["format"], "cpdip-runtime-log");
  fs::remove(junk);
  fs::remove(log);
}

TEST(CliRun, ExportHasTrajectoryColumnsThenTheRuntimes) {
  const fs::path log = Temp("cpdip_rt_export.log"), csv = Temp("cpdip_rt_export.csv");
  const Ran run =
      RunCli(Args({"run", "--duration", "0.2", "--log", log.string(), "--json"}, kUntimed));
  ASSERT_EQ(run.code, 0) << run.err;
  const Ran r = RunCli({"log", "export", log.string(), "--csv", csv.string()});
  ASSERT_EQ(r.code, 0) << r.err;
  std::ifstream in(csv);
  std::string header, first;
  std::getline(in, header);
  std::getline(in, first);
  EXPECT_TRUE(header.starts_with(
      "t,x,th1,th2,xd,th1d,th2d,u,x_meas,th1_meas,th2_meas,x_est,th1_est,th2_est,xd_est,"
      "th1d_est,th2d_est,"))
      << header;
  EXPECT_NE(header.find("latency_us,compute_us,supervisor,trip"), std::string::npos);
  // the first row: the fig6 switch-on state as the simulated rig's true state
  EXPECT_TRUE(first.starts_with("0.000000,0,0.02,-0.02,0,0,0,")) << first;
  int rows = 1;
  for (std::string line; std::getline(in, line);) ++rows;
  // one row per period run (an overrun passes deadlines over: cycles - executed)
  EXPECT_EQ(rows, nlohmann::json::parse(run.out)["executed"].get<int>());
  fs::remove(log);
  fs::remove(csv);
}

TEST(CliRun, VersionNamesTheSourceRevisionAndTheLogHeaderCarriesIt) {
  const Ran v = RunCli({"--version"});
  ASSERT_EQ(v.code, 0) << v.err;
  // the revision git gives for the source tree (the build's own is from
  // `git describe` at build time: the same commit in a fresh checkout)
  std::string rev = "unknown";
  const std::string cmd =
      std::string("git -C '") + CPDIP_SOURCE_DIR + "' rev-parse --short=12 HEAD 2>/dev/null";
  if (FILE* f = ::popen(cmd.c_str(), "r")) {
    char buf[64] = {};
    if (std::fgets(buf, sizeof(buf), f) != nullptr) rev = std::string(buf, std::strcspn(buf, "\n"));
    ::pclose(f);
  }
  EXPECT_TRUE(v.out.starts_with("cpdip " CPDIP_VERSION " (revision " + rev))
      << v.out << "(source HEAD " << rev << "; built from another revision? rebuild)";
  const fs::path log = Temp("cpdip_rt_version.log");
  ASSERT_EQ(RunCli(Args({"run", "--duration", "0.01", "--log", log.string()}, kUntimed)).code, 0);
  const nlohmann::json header = nlohmann::json::parse(runlog::ScanFile(log).header_json);
  EXPECT_EQ(header["program"].get<std::string>() + "\n", v.out);
  for (const char* key : {"rig", "scenario", "gain", "realtime", "limits", "period_s"}) {
    EXPECT_TRUE(header.contains(key)) << key;
  }
  fs::remove(log);
}

TEST(CliRun, AReplannedSwingUpBalancesARigFivePercentOffTheRunnersModel) {
  // the runner plans and replans on rigs/swingup.toml (its 2 N/V drive: the
  // built-in 1 N/V rig's swing against a rig 5% off is lost to 2 ms of
  // measurement delay, and so to the sanitizers' timing, docs/swingup.md);
  // the plant: both links 5% heavier, the drive 5% weaker
  const fs::path rig_file = fs::path(CPDIP_SOURCE_DIR) / "rigs" / "swingup.toml";
  std::ifstream in(rig_file);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (const auto& [from, to] :
       {std::pair<std::string, std::string>{"\nmass = 0.096\n", "\nmass = 0.1008\n"},
        {"\nmass = 0.12\n", "\nmass = 0.126\n"},
        {"\nnewton_per_volt = 2.0\n", "\nnewton_per_volt = 1.9\n"}}) {
    const std::size_t at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
  }
  const fs::path off = Temp("cpdip_rt_off.toml"), scenario = Temp("cpdip_rt_replan.toml");
  std::ofstream(off) << text;
  std::ofstream(scenario) << "preset = \"swingup\"\n[swingup]\nreplan_interval = 0.5\n"
                             "replan_latency = 0.25\n";
  const fs::path log = Temp("cpdip_rt_swing_off.log");
  const Swing s =
      SwungRun({"--params", off.string()}, log, {scenario.string(), "--params", rig_file.string()});
  EXPECT_TRUE(s.swung) << s.detail << s.pair.runner_err << s.pair.plant_err;
  const auto& sw = s.pair.runner["swingup"];
  ASSERT_TRUE(sw.is_object()) << s.detail;
  const auto& p = sw["replanning"];
  ASSERT_TRUE(p.is_object()) << s.detail;
  EXPECT_EQ(p["interval_s"].get<double>(), 0.5);
  EXPECT_EQ(p["latency_s"].get<double>(), 0.25);
  // asked every 0.5 s of the T s swing (after 0.5 .. T - 0.5 s; a period passed
  // over after an overrun asks nothing), or not while the planner was busy;
  // each ended in its period one way or another (how many in time is the
  // machine's: IPOPT under the sanitizers is slower)
  const auto n = [&p](const char* key) { return p[key].get<std::uint64_t>(); };
  EXPECT_GE(n("asked"), 1u) << p.dump();
  const auto asks =
      static_cast<std::uint64_t>(std::lround(swingup::SwingupSpec{}.duration_s / 0.5)) - 1;
  EXPECT_LE(n("asked") + n("busy"), asks) << p.dump();
  EXPECT_EQ(p["switched_at_s"].size() + n("late") + n("refused") + n("no_plan"), n("asked"))
      << p.dump();
  for (const auto& at : p["switched_at_s"]) {
    // in the period 0.25 s after a multiple of 0.5 s of the swing
    EXPECT_NEAR(std::fmod(at.get<double>(), 0.5), 0.25, 1e-9) << p.dump();
  }
  const std::string said = docs::RunText(s.pair.runner);
  EXPECT_NE(said.find("replanned every 0.5 s from the estimate, each due 0.25 s later"),
            std::string::npos)
      << said;
  fs::remove(off);
  fs::remove(scenario);
  fs::remove(log);
}

// The drive and the rail identified from the log of a real-time run, not
// only from a simulation's. `plant serve` runs a "true"
// rig that is not the built-in one (0.8 N/V, a 4 ms lag, a 2 ms dead time,
// 0.3 N of Coulomb friction on the rail; the encoders' quantisation its
// only noise); the runner balances it with the built-in rig's gain and
// Kalman filter, a 3 V chirp over 0.2 to 2 Hz added; `cpdip identify --log`
// fits the four keys back from the built-in rig. The exchange adds no dead
// time while every command reaches the stand-in before the period it is
// for (a measurement at the end of period k, its command applied through
// k + 1, as in `simulate`); a command late past that deadline acts a
// period later (the stand-in's `"held"` count). The keys within 3% as from
// a simulation (tests/unit/test_log_fit.cpp).
TEST(CliRun, TheDriveAndTheRailAreIdentifiedFromARealTimeRunsLog) {
  const fs::path rig = Temp("cpdip_rt_true.toml"), scenario = Temp("cpdip_rt_excite.toml");
  {
    const Proc params = Spawn("params", {"params"});
    ASSERT_EQ(Wait(params), 0);
    std::string text = Slurp(params.out);
    for (const auto& [from, to] :
         {std::pair<std::string, std::string>{"newton_per_volt = 1.0", "newton_per_volt = 0.8"},
          {"lag_s = 0.0", "lag_s = 0.004"},
          {"delay_s = 0.0", "delay_s = 0.002"},
          {"coulomb_friction = 0.0", "coulomb_friction = 0.3"}}) {
      const std::size_t at = text.find(from);
      ASSERT_NE(at, std::string::npos) << from;
      text.replace(at, from.size(), to);
    }
    std::ofstream(rig) << text;
  }
  std::ofstream(scenario) << "preset = \"fig6\"\n[estimator]\nkind = \"kalman\"\n"
                             "[excitation]\nkind = \"chirp\"\namplitude_v = 3.0\n"
                             "band_hz = [0.2, 2.0]\nstart_s = 0.5\nduration_s = 7.5\n";
  const fs::path log = Temp("cpdip_rt_excite.log");
  struct Fitted {
    Pair pair;
    int code = -1;
    std::string err;
    nlohmann::json json;
    double held_share = 1.0;  ///< of the armed periods, those the drive held a command over
  };
  const auto attempt = [&] {
    Fitted f;
    f.pair = BalancedRun([&] {
      return RunAgainstServe({"--params", rig.string()}, 8.0, log.string(), {scenario.string()});
    });
    const Proc fit =
        Spawn("identify", {"identify", "--log", log.string(), "--fit",
                           "actuator.newton_per_volt,actuator.lag_s,actuator.delay_s,"
                           "cart.coulomb_friction",
                           "--max-delay", "4", "--scenario", scenario.string(), "--json"});
    f.code = Wait(fit, 600s);
    f.err = Slurp(fit.err);
    if (f.code == 0) f.json = Json(fit);
    // (and the stand-in's own stalls: it moves its rig through the periods
    // it passed over with the command held, reading none)
    const auto count = [](const nlohmann::json& j, const char* key) {
      return j.contains(key) && j[key].is_number() ? j[key].get<double>() : 0.0;
    };
    f.held_share = (count(f.pair.plant["commands"], "held") + count(f.pair.plant, "skipped")) /
                   (8000.0 - 100.0);
    return f;
  };
  // What the log says the drive got is what the drive got only while every
  // command came in time: a command that missed its period was held over
  // it by the stand-in (`"held"`), a dead time a period longer that the
  // log does not show. So the keys are held to the truth on a run with
  // fewer than 0.2% of its periods held or passed over by the stand-in (one
  // more run if the first was not: the machine's timing), and on one with
  // more only to a fit that ends
  Fitted f = attempt();
  if (f.held_share >= 0.002) {
    Retrying(fmt::format("{:.1f}% of the periods held a late command", 100.0 * f.held_share));
    std::cout << "[ NOTE     ] the first run: " << f.pair.plant["commands"].dump() << ", skipped "
              << f.pair.plant["skipped"] << "\n";
    f = attempt();
  }
  const Pair& p = f.pair;
  ExpectBalanced(p);
  ASSERT_EQ(f.code, 0) << f.err;
  const nlohmann::json& j = f.json;
  const auto value = [&](const char* key) { return j["fitted"][key]["value"].get<double>(); };
  for (const auto& [k, v] : j["fitted"].items()) {
    EXPECT_TRUE(std::isfinite(v["value"].get<double>())) << k;
  }
  const auto held = p.plant["commands"]["held"].get<std::uint64_t>();
  if (f.held_share < 0.002) {
    // the dead time exact with every command in time, else up to a period more
    const double delay = value("actuator.delay_s");
    if (held == 0) {
      EXPECT_EQ(delay, 0.002) << j.dump(1);
    } else {
      EXPECT_TRUE(delay == 0.002 || delay == 0.003) << held << " held\n" << j.dump(1);
    }
    EXPECT_NEAR(value("actuator.newton_per_volt"), 0.8, 0.03 * 0.8) << j.dump(1);
    EXPECT_NEAR(value("actuator.lag_s"), 0.004, 0.03 * 0.004) << j.dump(1);
    EXPECT_NEAR(value("cart.coulomb_friction"), 0.3, 0.03 * 0.3) << j.dump(1);
    // and the loop closed again: the run's scenario on the fitted rig
    // predicts each channel's range (its width) within 10% of the logged.
    // A range is a peak, and the readings' counts make the command chatter,
    // so the peak moves with changes of the rig far inside the fit's
    // intervals (th2's by up to 10% on this run from 0.2% in the drive's
    // gain): the width held for a rig within them, the spread of the
    // predictions over the fitted rig and its draws (inside it, or its
    // nearer end within 10%)
    const nlohmann::json& c = j["calibration"];
    for (const char* ch : {"x_mm", "th1_deg", "th2_deg"}) {
      const double lo = c["spread"]["width_error"][ch][0].get<double>();
      const double hi = c["spread"]["width_error"][ch][1].get<double>();
      EXPECT_LE(lo > 0.0 ? lo : hi < 0.0 ? -hi : 0.0, 0.10) << ch << "\n" << c.dump(1);
      // the RMS, a mean over the run, hardly moves with the chatter (the
      // draws' within 1%): the fitted rig's within 5% of the logged, where
      // the start rig's (its drive 25% strong, no lag, no friction) misses
      // x's and th2's by 6 to 10%
      EXPECT_LE(std::abs(c["rms_error"]["fitted"][ch].get<double>()), 0.05) << ch << "\n"
                                                                            << c.dump(1);
    }
  } else {
    std::cout << "[ NOTE     ] " << 100.0 * f.held_share
              << "% of the periods held a late command twice: the keys not held to the truth\n";
  }
  std::cout << j["calibration"]["width_error"].dump() << "\n"
            << j["calibration"]["spread"]["width_error"].dump() << "\n"
            << j["calibration"]["rms_error"].dump() << "\n";
  std::cout << "held " << held << ", plant skipped " << p.plant["skipped"] << ", predicted "
            << p.runner["predicted"] << ", periods " << j["periods"] << ", skipped "
            << j["skipped_periods"] << "\n";
  for (const auto& [k, f] : j["fitted"].items()) {
    std::cout << k << " " << f["value"] << " " << f["ci95"] << "\n";
  }
  fs::remove(rig);
  fs::remove(scenario);
  fs::remove(log);
}

TEST(CliRun, ARigFileSetsTheLimitTheRunObeys) {
  // fig6's first command is -4.55 V (simulate's, on the built-in rig); a rig
  // file with a 3 V drive limit must clip it there
  const Ran rig = RunCli({"params", "--plain"});
  ASSERT_EQ(rig.code, 0) << rig.err;
  std::string text = rig.out;
  const std::size_t at = text.find("max_voltage = 10.0");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 18, "max_voltage = 3.0");
  const fs::path file = Temp("cpdip_rt_rig.toml");
  std::ofstream(file) << text;
  const Ran r =
      RunCli(Args({"run", "--params", file.string(), "--duration", "0.5", "--json"}, kUntimed));
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["ranges"]["u_v"][0].get<double>(), -3.0);
  EXPECT_LE(j["ranges"]["u_v"][1].get<double>(), 3.0);
  const Ran bad = RunCli({"run", "--params", "/nonexistent-rig.toml"});
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("/nonexistent-rig.toml"), std::string::npos) << bad.err;
  fs::remove(file);
}

TEST(CliRtCheck, ReportsTheTimerTheLoopAndTheirRatio) {
  const Ran r = RunCli({"rt-check", "--seconds", "1", "--json"});
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  const double timer_p99 = j["timer"]["p99_us"].get<double>();
  const double loop_p99 = j["loop"]["latency_us"]["p99"].get<double>();
  EXPECT_GT(timer_p99, 0.0);
  // the loop runs its whole time (late periods do not stop a measurement),
  // unless this machine held it up so long that the rig fell on its held
  // command meanwhile: a trip with periods passed over
  if (j["loop"]["stopped_by"] != "duration") {
    EXPECT_EQ(j["loop"]["stopped_by"], "trip");
    EXPECT_GT(j["loop"]["skipped"].get<int>(), 0) << j.dump(1);
  }
  // the documented ratio: the loop's p99 over the timer's, both of this run
  EXPECT_NEAR(j["ratio_p99"].get<double>(), loop_p99 / timer_p99, 1e-12);
  // cyclictest's figures when rt-tests is installed (scripts/deps.sh installs it)
  // (it needs SCHED_FIFO: root or CAP_SYS_NICE, which CI has)
  if (std::system("command -v cyclictest >/dev/null 2>&1") == 0 && ::geteuid() == 0) {
    ASSERT_FALSE(j["cyclictest"].is_null());
    EXPECT_LE(j["cyclictest"]["p50_us"].get<double>(), j["cyclictest"]["max_us"].get<double>());
  }
}

}  // namespace
}  // namespace cpdip
