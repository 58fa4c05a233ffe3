// The real-time runtime's per-period work besides the controller (issue 11):
// the protocol's CRC-32 against zlib's (the strongest common implementation),
// a datagram's encode and decode, a cycle record into the log's ring and its
// framing, a latency into the histogram.
#include <benchmark/benchmark.h>
#include <zlib.h>

#include <array>
#include <vector>

#include "bench_util.hpp"
#include "cpdip/runtime/log.hpp"
#include "cpdip/runtime/protocol.hpp"
#include "cpdip/runtime/realtime.hpp"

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
