// The generated C controller's period (cpdip codegen controller --preset
// fig6, in double, compiled as C99 into this program: bench/CMakeLists.txt)
// beside the C++ Controller and Supervisor it equals bit for bit. Both on
// the encoders' counts, both with the supervisor's checks: the figure to
// read is the ratio BM_GeneratedControllerStep / BM_ControllerAndSupervisorStep.

#include <benchmark/benchmark.h>

#include <array>
#include <cmath>
#include <vector>

#include "bench_fig6.h"
#include "bench_util.hpp"
#include "cpdip/control/controller.hpp"
#include "cpdip/docs/run.hpp"
#include "cpdip/loop/supervisor.hpp"
#include "cpdip/paper/presets.hpp"

namespace {

// 1024 readings of a slow swing, in counts
std::vector<std::array<std::int32_t, 3>> Counts(const cpdip::ControllerParams& p) {
  std::vector<std::array<std::int32_t, 3>> c(1024);
  for (std::size_t i = 0; i < c.size(); ++i) {
    const double t = 1e-3 * static_cast<double>(i);
    const double y[3] = {1e-3 * std::sin(t), 0.01 * std::cos(t), -0.01 * std::sin(t)};
    for (int j = 0; j < 3; ++j)
      c[i][j] = static_cast<std::int32_t>(std::lround(y[j] / p.resolution[j]));
  }
  return c;
}

void BM_ControllerAndSupervisorStep(benchmark::State& st) {
  const cpdip::rt::RunnerConfig cfg = cpdip::docs::RunnerConfigFor(cpdip::Preset("fig6"));
  cpdip::Controller c(cfg.controller);
  cpdip::Supervisor s(cfg.limits);
  const auto counts = Counts(cfg.controller);
  cpdip::Measurement m;
  m.in_counts = true;
  c.Reset(m);
  s.Arm();
  std::size_t i = 0;
  for (auto _ : st) {
    i = (i + 1) & (counts.size() - 1);
    m.t_s = 1e-3 * static_cast<double>(i);
    m.positions << counts[i][0], counts[i][1], counts[i][2];
    const cpdip::ControllerOutput out = c.Step(m);
    double u = s.Update(m, out, m.t_s);
    cpdip_bench::Opaque(u);
  }
}
BENCHMARK(BM_ControllerAndSupervisorStep);

void BM_GeneratedControllerStep(benchmark::State& st) {
  const cpdip::rt::RunnerConfig cfg = cpdip::docs::RunnerConfigFor(cpdip::Preset("fig6"));
  const auto counts = Counts(cfg.controller);
  bench_fig6_state s;
  bench_fig6_output out;
  bench_fig6_reset(&s, counts[0].data());
  bench_fig6_arm(&s);
  std::size_t i = 0;
  for (auto _ : st) {
    i = (i + 1) & (counts.size() - 1);
    bench_fig6_step(&s, counts[i].data(), 1, &out);
    cpdip_bench::Opaque(out.u_v);
  }
}
BENCHMARK(BM_GeneratedControllerStep);

}  // namespace
