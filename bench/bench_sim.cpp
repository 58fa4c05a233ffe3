// The closed-loop simulator: one 10 s ideal run and 1024 of them on all cores,
// against the same loop written competently in plain C (issues 5, 15).
#include <benchmark/benchmark.h>

#include <array>
#include <atomic>
#include <cmath>
#include <numbers>
#include <vector>

#include "bench_util.hpp"
#include "cpdip/control/controller.hpp"
#include "cpdip/loop/tuning.hpp"
#include "cpdip/paper/presets.hpp"
#include "cpdip/sim/simulator.hpp"
#include "plain_from_rig.hpp"
#include "tuning_hooks.hpp"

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

// the rig's whole loop, 10 s of fig6: encoders, the eq 32 filters, the +-10 V
// limit, the supervisor, the force-mode drive (against BM_ClosedLoop10s in the
// same run: what the signal chain and the safety checks cost)
void BM_ClosedLoop10sRig(benchmark::State& st) {
  cpdip::SimulationConfig c = cpdip::Preset("fig6");
  c.duration_s = 10.0;
  c.record = false;
  for (auto _ : st) {
    const cpdip::SimulationResult r = cpdip::Simulate(c);
    cpdip_bench::Opaque(r.summary.th1_max);
  }
}
BENCHMARK(BM_ClosedLoop10sRig)->Unit(benchmark::kMillisecond);

// the same loop in plain C: the baseline for BM_ClosedLoop10s
void BM_ClosedLoop10sBaselinePlainC(benchmark::State& st) {
  const PlainCpdip p = PlainFromRig(cpdip::DefaultRig());
  const cpdip::SimulationConfig c = IdealRun();
  double k[6], x0[6];
  for (int i = 0; i < 6; ++i) {
    k[i] = c.controller.K(0, i);
    x0[i] = c.x0[i];
  }
  // the same motion as Simulate's ideal loop (the same RK4 on the same model
  // in a different order of operations: rounding only, far below 1e-9)
  double x_end[6];
  plain_cpdip_closed_loop(&p, k, x0, 1e-3, 4, 10000, x_end);
  const cpdip::State ref = cpdip::Simulate(c).final_state;
  for (int i = 0; i < 6; ++i) {
    if (!(std::abs(x_end[i] - ref[i]) < 1e-9)) st.SkipWithError("the baseline's motion differs");
  }
  for (auto _ : st) {
    benchmark::DoNotOptimize(plain_cpdip_closed_loop(&p, k, x0, 1e-3, 4, 10000, nullptr));
  }
}
BENCHMARK(BM_ClosedLoop10sBaselinePlainC)->Unit(benchmark::kMillisecond);

// the 1024 ideal 10 s runs of BM_Batch1024: a grid of initial angles
std::vector<cpdip::SimulationConfig> Grid1024() {
  std::vector<cpdip::SimulationConfig> grid;
  for (int i = 0; i < 32; ++i) {
    for (int j = 0; j < 32; ++j) {
      cpdip::SimulationConfig c = IdealRun();
      c.x0 << 0.0, -0.05 + 0.1 * i / 31.0, -0.05 + 0.1 * j / 31.0, 0.0, 0.0, 0.0;
      grid.push_back(c);
    }
  }
  return grid;
}

// the same 1024 runs in plain C, one after another on one thread: the
// yardstick of BM_Batch1024 (issue 15: at most 0.08x of this)
void BM_Batch1024BaselinePlainC(benchmark::State& st) {
  const PlainCpdip p = PlainFromRig(cpdip::DefaultRig());
  const std::vector<cpdip::SimulationConfig> grid = Grid1024();
  double k[6];
  for (int i = 0; i < 6; ++i) k[i] = grid[0].controller.K(0, i);
  for (auto _ : st) {
    double sum = 0.0;
    for (const cpdip::SimulationConfig& c : grid) {
      sum += plain_cpdip_closed_loop(&p, k, c.x0.data(), 1e-3, 4, 10000, nullptr);
    }
    cpdip_bench::Opaque(sum);
  }
}
BENCHMARK(BM_Batch1024BaselinePlainC)->Unit(benchmark::kMillisecond)->Iterations(1);

// the 1024 ideal 10 s runs of Grid1024 through SimulateBatch on `threads`
// threads (0: all cores)
void RunBatch1024(benchmark::State& st, int threads) {
  const std::vector<cpdip::SimulationConfig> grid = Grid1024();
  for (auto _ : st) {
    const auto results = cpdip::SimulateBatch(grid, threads);
    cpdip_bench::Opaque(results.back().summary.th1_max);
  }
}

// on both cores: issue 15's target, at most 0.08x of the baseline above
void BM_Batch1024(benchmark::State& st) { RunBatch1024(st, 0); }
BENCHMARK(BM_Batch1024)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

// the same batch on one thread: against BM_Batch1024, how the lanes scale to
// both cores; against the baseline, what the SIMD lanes alone give
void BM_Batch1024OneThread(benchmark::State& st) { RunBatch1024(st, 1); }
BENCHMARK(BM_Batch1024OneThread)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

// `cpdip batch --preset fig6 --th1 -0.1:0.1:20 --th2 -0.1:0.1:20 --duration 2`:
// 400 runs through the rig's chain (encoders, eq 32's filters or a Kalman
// filter, +-10 V) on all cores. The Kalman filter's batch against the
// filters' is what a model-based estimator costs a grid: its period, and
// its design (a DARE) once for the grid, not once per run (target: at most
// 1.2x)
void RunBatch400(benchmark::State& st, cpdip::EstimatorKind kind) {
  std::vector<cpdip::SimulationConfig> grid;
  for (int i = 0; i < 20; ++i) {
    for (int j = 0; j < 20; ++j) {
      cpdip::SimulationConfig c = cpdip::Preset("fig6");
      c.controller.estimator = kind;
      c.duration_s = 2.0;
      c.record = false;
      c.x0[1] = -0.1 + 0.2 * i / 19.0;
      c.x0[2] = -0.1 + 0.2 * j / 19.0;
      grid.push_back(c);
    }
  }
  for (auto _ : st) {
    const auto results = cpdip::SimulateBatch(grid, 0);
    cpdip_bench::Opaque(results.back().summary.th1_max);
  }
}
void BM_Batch400Filters(benchmark::State& st) { RunBatch400(st, cpdip::EstimatorKind::kFilters); }
BENCHMARK(BM_Batch400Filters)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);
void BM_Batch400Kalman(benchmark::State& st) { RunBatch400(st, cpdip::EstimatorKind::kKalman); }
BENCHMARK(BM_Batch400Kalman)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

}  // namespace

namespace {

// 1024 readings of a slow swing, the same for both benchmarks below
std::vector<std::array<double, 3>> Readings() {
  std::vector<std::array<double, 3>> y(1024);
  for (std::size_t i = 0; i < y.size(); ++i) {
    const double t = 1e-3 * static_cast<double>(i);
    y[i] = {1e-3 * std::sin(t), 0.01 * std::cos(t), -0.01 * std::sin(t)};
  }
  return y;
}

// one period of the rig's computer on moving readings (so that nothing is
// constant-folded); with `feed_back`,
// the command goes back to the controller as the one the plant got (what a
// model-based estimator predicts with, as StepPeriod tells it)
void StepLoop(benchmark::State& st, cpdip::Controller& c, bool feed_back) {
  const std::vector<std::array<double, 3>> y = Readings();
  cpdip::Measurement m;
  c.Reset(m);
  std::size_t i = 0;
  for (auto _ : st) {
    i = (i + 1) & (y.size() - 1);
    m.t_s = 1e-3 * static_cast<double>(i);
    m.positions << y[i][0], y[i][1], y[i][2];
    cpdip::ControllerOutput out = c.Step(m);
    if (feed_back) c.Applied(out.u_v);
    cpdip_bench::Opaque(out.u_v);
  }
}

// three eq 32 filters, u = -K (xh - x_ref), the +-10 V limit
void BM_ControllerStep(benchmark::State& st) {
  cpdip::ControllerParams p = cpdip::ControllerParams::FromRig(cpdip::DefaultRig());
  p.K = cpdip::Preset("fig6").controller.K;
  cpdip::Controller c(p);
  StepLoop(st, c, false);
}
BENCHMARK(BM_ControllerStep);

// BM_ControllerStep inside a tuned loop (loop/tuning.hpp, as RunLoop runs
// it): each period polls the inbox and checks whether the ramp or the
// settling is due before the Step. Idle: no set ever comes.
// HandOver: a set (the same gain and x_ref moved 1 mm, so the ramp and the
// bumpless transfer run too) published and taken every 1000th period, a
// second of a 1 kHz loop; the publishing is another thread's work in a run,
// counted here. Both against BM_ControllerStep in the same run: at most
// 1.05x is the target.
void ControllerStepTuned(benchmark::State& st, std::int64_t every) {
  cpdip::SimulationConfig cfg = cpdip::Preset("fig6");
  // (BM_ControllerStep's controller: the rig's, eq 31's gain)
  cpdip::ControllerParams p = cpdip::ControllerParams::FromRig(cpdip::DefaultRig());
  p.K = cfg.controller.K;
  cpdip::Controller c(p);
  cpdip::Supervisor sup(cpdip::EffectiveSupervisorLimits(cfg));
  cpdip_bench::TuningHooks hooks(cfg, p, every);
  const std::vector<std::array<double, 3>> y = Readings();
  cpdip::Measurement m;
  c.Reset(m);
  std::size_t i = 0;
  std::int64_t k = 0;
  for (auto _ : st) {
    i = (i + 1) & (y.size() - 1);
    ++k;
    hooks.Period(k, c, sup);
    m.t_s = 1e-3 * static_cast<double>(i);
    m.positions << y[i][0], y[i][1], y[i][2];
    cpdip::ControllerOutput out = c.Step(m);
    cpdip_bench::Opaque(out.u_v);
  }
}
void BM_ControllerStepTuningIdle(benchmark::State& st) { ControllerStepTuned(st, 0); }
BENCHMARK(BM_ControllerStepTuningIdle);
void BM_ControllerStepTuningHandOver(benchmark::State& st) { ControllerStepTuned(st, 1000); }
BENCHMARK(BM_ControllerStepTuningHandOver);

// a change's check off the loop: a new gain from Q and R designed on the
// run's rig and period (the discrete LQR) and its sampled loop analysed
// (eq 32's filters, the drive), what a set of /cpdip/controller/Q does
// (target: within 50 ms)
void BM_TuningRedesign(benchmark::State& st) {
  cpdip::SimulationConfig cfg = cpdip::Preset("fig6");
  const cpdip::ControllerParams p = cpdip::EffectiveControllerParams(cfg);
  const cpdip::TuningModel model =
      cpdip::TuningModelFor(cfg, p, cpdip::EffectiveSupervisorLimits(cfg));
  const std::vector<cpdip::ParameterAssignment> set = {
      {"/cpdip/controller/Q", {10, 100, 100, 0, 0.1, 0.1}, false},
      {"/cpdip/controller/R", {0.01}, false}};
  for (auto _ : st) {
    const cpdip::TuningOutcome o = model.Check(model.initial(), set);
    if (!o.accepted) st.SkipWithError(o.message.c_str());
    cpdip_bench::Opaque(o.set.K[0]);
  }
}
BENCHMARK(BM_TuningRedesign)->Unit(benchmark::kMillisecond);

// the same period with a model-based estimator in place of eq 32's filters
// (issue 29: the Kalman filter's target is at most 2x BM_ControllerStep):
// the prediction with the applied command, the update, the law, the limit
void ControllerStepWith(benchmark::State& st, cpdip::EstimatorKind kind) {
  cpdip::SimulationConfig cfg = cpdip::Preset("fig7");
  cfg.controller.estimator = kind;
  cpdip::Controller c(cpdip::EffectiveControllerParams(cfg));
  StepLoop(st, c, true);
}
void BM_KalmanControllerStep(benchmark::State& st) {
  ControllerStepWith(st, cpdip::EstimatorKind::kKalman);
}
BENCHMARK(BM_KalmanControllerStep);
void BM_EkfControllerStep(benchmark::State& st) {
  ControllerStepWith(st, cpdip::EstimatorKind::kExtendedKalman);
}
BENCHMARK(BM_EkfControllerStep);

// the same period written plainly: three Direct Form II transposed biquads,
// a six-term dot product, a clamp (the baseline for BM_ControllerStep)
struct PlainFilter {
  double b0, b2, a1, a2, s1, s2;
  double Step(double u) {
    const double y = b0 * u + s1;
    s1 = -a1 * y + s2;
    s2 = b2 * u - a2 * y;
    return y;
  }
};
PlainFilter MakePlainFilter(double fc, double zeta, double ts) {
  const double w = 2.0 * std::numbers::pi * fc, k = 2.0 / ts;
  const double a0 = k * k + 2.0 * zeta * w * k + w * w;
  const double b0 = w * w * k / a0;
  return {b0, -b0, 2.0 * (w * w - k * k) / a0, (k * k - 2.0 * zeta * w * k + w * w) / a0, 0, 0};
}
void BM_ControllerStepBaselinePlainC(benchmark::State& st) {
  const cpdip::Gain kk = cpdip::Preset("fig6").controller.K;
  double k[6];
  for (int i = 0; i < 6; ++i) k[i] = kk(0, i);
  PlainFilter f[3] = {MakePlainFilter(50, 0.9, 1e-3), MakePlainFilter(10, 0.9, 1e-3),
                      MakePlainFilter(10, 0.9, 1e-3)};
  // the state lives in memory from one period to the next, as a controller's
  // does between a loop's I/O calls (and as the Controller's does here)
  benchmark::DoNotOptimize(&f[0]);
  const std::vector<std::array<double, 3>> y = Readings();
  std::size_t n = 0;
  for (auto _ : st) {
    n = (n + 1) & (y.size() - 1);
    double u = 0.0;
    for (int i = 0; i < 3; ++i) u -= k[i] * y[n][i] + k[3 + i] * f[i].Step(y[n][i]);
    u = u > 10.0 ? 10.0 : (u < -10.0 ? -10.0 : u);
    cpdip_bench::Opaque(u);
  }
}
BENCHMARK(BM_ControllerStepBaselinePlainC);

}  // namespace
