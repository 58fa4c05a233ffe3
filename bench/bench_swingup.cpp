// BM_SwingupPlan: the swing-up plan of the built-in rig (3 s, 150
// Hermite-Simpson intervals, the links within 10 rad/s) solved by IPOPT,
// cold (from the smooth-step guess) and warm (from the same problem's
// solution and multipliers, as a re-plan after a small change starts).
// Issue 26's target: a warm plan under a second.
#include <benchmark/benchmark.h>

#include "cpdip/model/rig.hpp"
#include "cpdip/swingup/plan.hpp"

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

}  // namespace
