// The Euler-Lagrange model's hot path: one f(x, u), one RK4 step.
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "bench_util.hpp"
#include "cpdip/model/brayton_moser.hpp"
#include "cpdip/model/euler_lagrange.hpp"
#include "cpdip/numerics/rk4.hpp"
#include "cpdip/plant/derivatives.hpp"
#include "plain_from_rig.hpp"

namespace {

using cpdip::State;

State SwingState() {
  State x;
  x << 0.05, 0.3, -0.5, 0.2, 1.0, -1.5;  // away from any special angle
  return x;
}

// BM_Dynamics: one evaluation of f(x, u) (issue 2 target: <= 35 ns)
void BM_Dynamics(benchmark::State& st) {
  const cpdip::EulerLagrangeModel model(cpdip::DefaultRig());
  State x = SwingState();
  double force = 1.5;
  for (auto _ : st) {
    cpdip_bench::Opaque(x);
    cpdip_bench::Opaque(force);
    State xd = model.Derivative(x, force);
    cpdip_bench::Opaque(xd);
  }
}
BENCHMARK(BM_Dynamics);

// the same f(x, u) written the plain C way: the baseline for BM_Dynamics
void BM_DynamicsBaselinePlainC(benchmark::State& st) {
  const PlainCpdip p = PlainFromRig(cpdip::DefaultRig());
  State x = SwingState();
  double force = 1.5;
  double xd[6];
  for (auto _ : st) {
    cpdip_bench::Opaque(x);
    cpdip_bench::Opaque(force);
    plain_cpdip_derivative(&p, x.data(), force, xd);
    cpdip_bench::Opaque(xd);
  }
}
BENCHMARK(BM_DynamicsBaselinePlainC);

// one RK4 step (four evaluations of f)
void BM_Rk4Step(benchmark::State& st) {
  const cpdip::EulerLagrangeModel model(cpdip::DefaultRig());
  State x = SwingState();
  const auto f = [&model](const State& s) { return model.Derivative(s, 1.5); };
  for (auto _ : st) {
    cpdip_bench::Opaque(x);
    State next = cpdip::Rk4Step(f, x, 2.5e-4);
    cpdip_bench::Opaque(next);
  }
}
BENCHMARK(BM_Rk4Step);

// the yardstick: "a plain C RK4 step of this model measured 164 ns"
void BM_Rk4StepBaselinePlainC(benchmark::State& st) {
  const PlainCpdip p = PlainFromRig(cpdip::DefaultRig());
  const State x0 = SwingState();
  State x = x0;
  for (auto _ : st) {
    x = x0;
    cpdip_bench::Opaque(x);
    plain_cpdip_rk4(&p, x.data(), 1.5, 2.5e-4);
    cpdip_bench::Opaque(x);
  }
}
BENCHMARK(BM_Rk4StepBaselinePlainC);

}  // namespace

namespace {

// the state derivative through the Brayton-Moser equations (issue 5 offers it
// as the simulator's plant); compare with BM_Dynamics in the same run
void BM_DynamicsBraytonMoser(benchmark::State& st) {
  const cpdip::BraytonMoserModel model(cpdip::DefaultRig());
  State x = SwingState();
  double force = 1.5;
  for (auto _ : st) {
    cpdip_bench::Opaque(x);
    cpdip_bench::Opaque(force);
    State xd = model.MechanicalDerivative(x, force);
    cpdip_bench::Opaque(xd);
  }
}
BENCHMARK(BM_DynamicsBraytonMoser);

}  // namespace

// The derivative on many states (the Python module's vectorised
// Model.derivative): the batch's SIMD lanes on one thread against the
// scalar Derivative in a loop over the same 4096 states (the Python module
// splits larger arrays over the cores, bench/python_bench.py measures that
// against numpy).
namespace {
std::vector<double> ManyStates(std::size_t n) {
  std::vector<double> x(6 * n);
  for (std::size_t i = 0; i < x.size(); ++i) x[i] = std::sin(0.37 * static_cast<double>(i));
  return x;
}
}  // namespace

static void BM_DerivativesLanes(benchmark::State& state) {
  const cpdip::EulerLagrangeModel model(cpdip::DefaultRig());
  const std::size_t n = 4096;
  const std::vector<double> x = ManyStates(n);
  std::vector<double> out(6 * n);
  const double force = 1.0;
  for (auto _ : state) {
    cpdip::Derivatives(model, x.data(), &force, 0, out.data(), n, 1);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(n));
}
BENCHMARK(BM_DerivativesLanes);

static void BM_DerivativesScalarLoop(benchmark::State& state) {
  const cpdip::EulerLagrangeModel model(cpdip::DefaultRig());
  const std::size_t n = 4096;
  const std::vector<double> x = ManyStates(n);
  std::vector<double> out(6 * n);
  for (auto _ : state) {
    for (std::size_t i = 0; i < n; ++i) {
      const cpdip::State s = Eigen::Map<const cpdip::State>(x.data() + 6 * i);
      Eigen::Map<cpdip::State>(out.data() + 6 * i) = model.Derivative(s, 1.0);
    }
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(n));
}
BENCHMARK(BM_DerivativesScalarLoop);
