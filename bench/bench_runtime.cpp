// The real-time runtime's per-period work besides the controller (issue 11):
// the protocol's CRC-32 against zlib's (the strongest common implementation),
// a datagram's encode and decode (and over a serial line, framed), a cycle record into the log's
// ring and its framing, a latency into the histogram.
#include <benchmark/benchmark.h>
#include <zlib.h>

#include <array>
#include <vector>

#include "bench_util.hpp"
#include "cpdip/loop/tuning.hpp"
#include "cpdip/paper/presets.hpp"
#include "cpdip/runtime/log.hpp"
#include "cpdip/runtime/loop_plant.hpp"
#include "cpdip/runtime/protocol.hpp"
#include "cpdip/runtime/realtime.hpp"
#include "cpdip/sim/simulator.hpp"
#include "cpdip_fw/framing.h"
#include "tuning_hooks.hpp"

namespace {

std::array<std::uint8_t, 44> SomeBytes() {
  std::array<std::uint8_t, 44> b{};
  for (std::size_t i = 0; i < b.size(); ++i) b[i] = static_cast<std::uint8_t>(i * 37 + 11);
  return b;
}

// CRC-32 of a measurement's 44 bytes (Boost.CRC, table-driven, a byte at a time)
void BM_Crc32Datagram(benchmark::State& st) {
  auto b = SomeBytes();
  for (auto _ : st) {
    benchmark::DoNotOptimize(b.data());
    benchmark::DoNotOptimize(cpdip::protocol::Crc32(b));
  }
}
BENCHMARK(BM_Crc32Datagram);

// the same CRC by zlib (slice-by-N tables): the baseline for BM_Crc32Datagram
void BM_Crc32DatagramBaselineZlib(benchmark::State& st) {
  auto b = SomeBytes();
  for (auto _ : st) {
    benchmark::DoNotOptimize(b.data());
    benchmark::DoNotOptimize(crc32(0L, b.data(), static_cast<uInt>(b.size())));
  }
}
BENCHMARK(BM_Crc32DatagramBaselineZlib);

// a measurement encoded and decoded (both CRCs included)
void BM_DatagramRoundTrip(benchmark::State& st) {
  cpdip::protocol::MeasurementDatagram m;
  m.counts = {123, -456, 789};
  std::array<std::uint8_t, cpdip::protocol::kMeasurementSize> b;
  cpdip::protocol::MeasurementDatagram d;
  for (auto _ : st) {
    ++m.sequence;
    cpdip::protocol::Encode(m, b);
    benchmark::DoNotOptimize(cpdip::protocol::Decode(b, d));
    benchmark::DoNotOptimize(d.counts[1]);
  }
}
BENCHMARK(BM_DatagramRoundTrip);

// The same over a serial line (docs/protocol.md, "Over a serial line"): the
// measurement encoded, COBS-framed, taken off the line a byte at a time by
// the deframer, decoded. Read as a ratio to BM_DatagramRoundTrip in the same
// run: what the framing adds to a period (the frame's 50 bytes take 540 us
// on the wire at 921600 baud, so the CPU's share is small either way).
void BM_SerialFrameRoundTrip(benchmark::State& st) {
  cpdip::protocol::MeasurementDatagram m;
  m.counts = {123, -456, 789};
  std::array<std::uint8_t, cpdip::protocol::kMeasurementSize> b;
  std::array<std::uint8_t, CPDIP_FW_FRAME_MAX> line;
  cpdip_fw_deframer deframer;
  cpdip_fw_deframer_reset(&deframer);
  cpdip::protocol::MeasurementDatagram d;
  for (auto _ : st) {
    ++m.sequence;
    cpdip::protocol::Encode(m, b);
    const long framed = cpdip_fw_frame_encode(b.data(), b.size(), line.data(), line.size());
    std::size_t n = 0;
    for (long i = 0; i < framed; ++i) {
      if (cpdip_fw_deframer_push(&deframer, line[static_cast<std::size_t>(i)], &n) == 1) {
        benchmark::DoNotOptimize(cpdip::protocol::Decode(std::span(deframer.buf, n), d));
      }
    }
    benchmark::DoNotOptimize(d.counts[1]);
  }
}
BENCHMARK(BM_SerialFrameRoundTrip);

// what the loop's thread does for the log: one cycle record into the ring
// (the consumer pops it back in the same thread, so the ring never fills)
void BM_LogRingPushPop(benchmark::State& st) {
  cpdip::runlog::Ring ring(1u << 14);
  cpdip::runlog::Ring::Item item, out;
  for (auto _ : st) {
    ++item.cycle.cycle;
    benchmark::DoNotOptimize(ring.Push(item));
    benchmark::DoNotOptimize(ring.Pop(out));
  }
}
BENCHMARK(BM_LogRingPushPop);

// One period of the runtime's loop against the simulated rig, without the
// clock's sleep: the rig advanced a period, read, the controller, the
// supervisor, the write, one cycle record into the log's ring (popped back
// here so that it never fills). Tuned: the same with the tuning hooks of
// RunLoop (the inbox polled, the due check) and a set handed over every
// 1000th period (the gain kept, x_ref moved 1 mm: the ramp and the
// transfer run). The target: Tuned at most 1.05x the plain period.
void RuntimePeriod(benchmark::State& st, bool tuned) {
  cpdip::SimulationConfig cfg = cpdip::Preset("fig6");
  const cpdip::ControllerParams p = cpdip::EffectiveControllerParams(cfg);
  cpdip::Controller c(p);
  cpdip::Supervisor sup(cpdip::EffectiveSupervisorLimits(cfg));
  sup.Arm();
  cpdip::rt::SimulatedLoopPlant plant(cpdip::EffectivePlantParams(cfg), cfg.x0);
  cpdip_bench::TuningHooks hooks(cfg, p, 1000);
  cpdip::runlog::Ring ring(1u << 14);
  cpdip::runlog::Ring::Item item, popped;
  c.Reset(plant.Read());
  std::int64_t k = 0;
  for (auto _ : st) {
    ++k;
    plant.Elapse(1, p.period_s, false);
    const cpdip::Measurement m = plant.Read();
    if (tuned) hooks.Period(k, c, sup);
    const cpdip::ControllerOutput out = c.Step(m);
    const double u = sup.Update(m, out, static_cast<double>(k) * p.period_s);
    plant.Write(u);
    c.Applied(u);
    item.cycle.cycle = static_cast<std::uint64_t>(k);
    item.cycle.u_v = u;
    benchmark::DoNotOptimize(ring.Push(item));
    benchmark::DoNotOptimize(ring.Pop(popped));
    // (a fallen rig would make the periods cheaper: started again upright)
    if (sup.tripped()) st.SkipWithError("the rig tripped");
  }
}
void BM_RuntimePeriod(benchmark::State& st) { RuntimePeriod(st, false); }
BENCHMARK(BM_RuntimePeriod);
void BM_RuntimePeriodTuned(benchmark::State& st) { RuntimePeriod(st, true); }
BENCHMARK(BM_RuntimePeriodTuned);

// what the writer's thread does per cycle: encode and frame it (CRC-32C)
void BM_LogCycleRecordFrame(benchmark::State& st) {
  cpdip::runlog::CycleRecord c;
  std::vector<std::uint8_t> buffer;
  buffer.reserve(1u << 20);
  std::uint8_t payload[cpdip::runlog::kCyclePayload];
  std::uint64_t seq = 0;
  for (auto _ : st) {
    ++c.cycle;
    cpdip::runlog::EncodePayload(c, payload);
    cpdip::runlog::AppendRecord(buffer, cpdip::runlog::RecordType::kCycle, ++seq,
                                {payload, cpdip::runlog::kCyclePayload});
    if (buffer.size() > (1u << 19)) buffer.clear();
  }
}
BENCHMARK(BM_LogCycleRecordFrame);

void BM_HistogramAdd(benchmark::State& st) {
  cpdip::rt::Histogram h;
  std::int64_t ns = 12345;
  for (auto _ : st) {
    ns = (ns * 1103515245 + 12345) & 0xFFFFF;  // up to ~1 ms
    h.Add(ns);
  }
  double count = static_cast<double>(h.count());
  cpdip_bench::Opaque(count);
}
BENCHMARK(BM_HistogramAdd);

}  // namespace
