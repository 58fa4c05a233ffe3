// The closed-loop simulator: one 10 s ideal run and 1024 of them on all cores,
// against the same loop written in plain C (issue 5).
#include <benchmark/benchmark.h>

#include <numbers>

#include "bench_util.hpp"
#include "cpdip/paper/presets.hpp"
#include "plain_from_rig.hpp"

namespace {

cpdip::SimulationConfig IdealRun() {
  cpdip::SimulationConfig c = cpdip::Preset("fig6");
  c.ideal = true;
  c.duration_s = 10.0;  // 10 000 controller updates, 40 000 RK4 steps
  c.record = false;
  return c;
}

void BM_ClosedLoop10s(benchmark::State& st) {
  const cpdip::SimulationConfig c = IdealRun();
  for (auto _ : st) {
    const cpdip::SimulationResult r = cpdip::Simulate(c);
    cpdip_bench::Opaque(r.summary.th1_max);
  }
}
BENCHMARK(BM_ClosedLoop10s)->Unit(benchmark::kMillisecond);

// the same loop in plain C: the baseline for BM_ClosedLoop10s
void BM_ClosedLoop10sBaselinePlainC(benchmark::State& st) {
  const PlainCpdip p = PlainFromRig(cpdip::DefaultRig());
  const cpdip::SimulationConfig c = IdealRun();
  double k[6], x0[6];
  for (int i = 0; i < 6; ++i) {
    k[i] = c.controller.K(0, i);
    x0[i] = c.x0[i];
  }
  for (auto _ : st) {
    benchmark::DoNotOptimize(plain_cpdip_closed_loop(&p, k, x0, 1e-3, 4, 10000));
  }
}
BENCHMARK(BM_ClosedLoop10sBaselinePlainC)->Unit(benchmark::kMillisecond);

// 1024 ideal 10 s runs from a grid of initial angles, on both cores
void BM_Batch1024(benchmark::State& st) {
  std::vector<cpdip::SimulationConfig> grid;
  for (int i = 0; i < 32; ++i) {
    for (int j = 0; j < 32; ++j) {
      cpdip::SimulationConfig c = IdealRun();
      c.x0 << 0.0, -0.05 + 0.1 * i / 31.0, -0.05 + 0.1 * j / 31.0, 0.0, 0.0, 0.0;
      grid.push_back(c);
    }
  }
  for (auto _ : st) {
    const auto results = cpdip::SimulateBatch(grid, 0);
    cpdip_bench::Opaque(results.back().summary.th1_max);
  }
}
BENCHMARK(BM_Batch1024)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

}  // namespace
