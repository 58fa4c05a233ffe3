// BM_SwingupPlan: the swing-up plan of the built-in rig (3 s, 150
// Hermite-Simpson intervals, the links within 10 rad/s) solved by IPOPT,
// cold (from the smooth-step guess) and warm (from the same problem's
// solution and multipliers, as a re-plan after a small change starts).
// Issue 26's target: a warm plan under a second.
//
// BM_ControllerStepTracking: one period of the controller in its swing-up
// mode (the eq 32 filters on the tracking error, u = u_plan - K(t) (xh -
// x_plan)), beside bench_sim.cpp's BM_ControllerStep (the stationary law)
// in the same run; issue 26's target: at most 1.5x its time. With the
// Kalman filter along the plan (BM_TvkfControllerStepTracking) and the EKF
// (BM_EkfControllerStepTracking) in its place: the estimators of the swing
// that docs/swingup.md compares.
#include <benchmark/benchmark.h>

#include <cmath>
#include <optional>

#include "bench_util.hpp"
#include "cpdip/control/controller.hpp"
#include "cpdip/model/rig.hpp"
#include "cpdip/paper/presets.hpp"
#include "cpdip/swingup/plan.hpp"
#include "cpdip/swingup/setup.hpp"

namespace {

cpdip::swingup::PlanRequest Request() {
  cpdip::swingup::PlanRequest r;
  r.limits = cpdip::swingup::LimitsOf(cpdip::DefaultRig());
  r.limits.max_link_rate_rad_s = 10.0;
  r.duration_s = 3.0;
  r.intervals = 150;
  return r;
}

void BM_SwingupPlan(benchmark::State& st, bool warm) {
  const cpdip::Rig rig = cpdip::DefaultRig();
  const cpdip::swingup::PlanRequest r = Request();
  const cpdip::swingup::Plan start = cpdip::swingup::PlanSwingUp(rig, r);
  if (!start.feasible) {
    st.SkipWithError("the built-in rig's plan did not converge");
    return;
  }
  int iterations = 0;
  for (auto _ : st) {
    const cpdip::swingup::Plan p = cpdip::swingup::PlanSwingUp(rig, r, warm ? &start : nullptr);
    if (!p.feasible) {
      st.SkipWithError("a plan did not converge");
      break;
    }
    iterations = p.solver.iterations;
    benchmark::DoNotOptimize(p.energy_v2s);
  }
  st.counters["ipopt_iterations"] = iterations;
}

BENCHMARK_CAPTURE(BM_SwingupPlan, cold, false)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK_CAPTURE(BM_SwingupPlan, warm, true)->Unit(benchmark::kMillisecond)->Iterations(10);

// BM_SwingupReplan: a replan as the swing runs it, warm from the plan in
// use: the preset's plan (5 s), 1 s along it, from its state there
// perturbed (2 cm, 0.03 rad on each link, 0.1 per s on each rate) to
// upright over the remaining 4 s, at the preset's interval density (120
// intervals).
// Issue 38's target: at most half the replanning interval.
void BM_SwingupReplan(benchmark::State& st) {
  const cpdip::Rig rig = cpdip::DefaultRig();
  const cpdip::swingup::SwingupSpec spec;
  const cpdip::swingup::PlanRequest nominal = spec.Request(rig);
  const cpdip::swingup::Plan plan = cpdip::swingup::PlanSwingUp(rig, nominal);
  if (!plan.feasible) {
    st.SkipWithError("the preset's plan did not converge");
    return;
  }
  const double t0 = 1.0;
  cpdip::swingup::PlanRequest r = nominal;
  cpdip::State from = plan.x[static_cast<std::size_t>(std::lround(t0 / plan.period_s))];
  from += (cpdip::State() << 0.02, 0.03, -0.03, 0.1, 0.1, -0.1).finished();
  r.start = from;
  r.warm_offset_s = t0;
  r.duration_s = plan.duration_s - t0;
  r.intervals = static_cast<int>(std::ceil(nominal.intervals * r.duration_s / plan.duration_s));
  int iterations = 0;
  for (auto _ : st) {
    const cpdip::swingup::Plan p = cpdip::swingup::PlanSwingUp(rig, r, &plan);
    if (!p.feasible) {
      st.SkipWithError("the replan did not converge");
      break;
    }
    iterations = p.solver.iterations;
    benchmark::DoNotOptimize(p.energy_v2s);
  }
  st.counters["ipopt_iterations"] = iterations;
}
BENCHMARK(BM_SwingupReplan)->Unit(benchmark::kMillisecond)->Iterations(5);

void ControllerStepTrackingWith(benchmark::State& st, std::optional<cpdip::EstimatorKind> kind) {
  cpdip::SimulationConfig c = cpdip::Preset("swingup");
  if (kind) c.controller.estimator = *kind;
  cpdip::ControllerParams p = cpdip::EffectiveControllerParams(c);
  const cpdip::TrackingSchedule& s = *p.tracking;
  cpdip::Controller controller(p);
  // readings near the plan (so the filters see a tracking error that moves)
  const std::size_t n = s.x.size() - 1;
  std::vector<std::array<double, 3>> y(n);
  for (std::size_t k = 0; k < n; ++k) {
    const double wobble = 1e-3 * std::sin(0.37 * static_cast<double>(k));
    y[k] = {s.x[k][0] + wobble, s.x[k][1] - wobble, s.x[k][2] + 2 * wobble};
  }
  cpdip::Measurement m;
  m.positions << y[0][0], y[0][1], y[0][2];
  controller.Reset(m);
  std::size_t k = 0;
  for (auto _ : st) {
    if (++k == n) {  // once per plan (4000 periods): start the swing again
      k = 0;
      controller.Reset(m);
    }
    m.t_s = 1e-3 * static_cast<double>(k);
    m.positions << y[k][0], y[k][1], y[k][2];
    cpdip::ControllerOutput out = controller.Step(m);
    cpdip_bench::Opaque(out.u_v);
  }
}
// the preset's estimator: eq 32's filters on the tracking error in the
// swing (filters-kalman)
void BM_ControllerStepTracking(benchmark::State& st) { ControllerStepTrackingWith(st, {}); }
BENCHMARK(BM_ControllerStepTracking);
// the Kalman filter along the plan in the swing (tvkf), and the EKF
void BM_TvkfControllerStepTracking(benchmark::State& st) {
  ControllerStepTrackingWith(st, cpdip::EstimatorKind::kPlanKalman);
}
BENCHMARK(BM_TvkfControllerStepTracking);
void BM_EkfControllerStepTracking(benchmark::State& st) {
  ControllerStepTrackingWith(st, cpdip::EstimatorKind::kExtendedKalman);
}
BENCHMARK(BM_EkfControllerStepTracking);
void BM_FiltersControllerStepTracking(benchmark::State& st) {
  ControllerStepTrackingWith(st, cpdip::EstimatorKind::kFilters);
}
BENCHMARK(BM_FiltersControllerStepTracking);

}  // namespace
