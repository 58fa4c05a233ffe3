// The Euler-Lagrange model's hot path: one f(x, u), one RK4 step.
#include <benchmark/benchmark.h>

#include "bench_util.hpp"
#include "cpdip/model/brayton_moser.hpp"
#include "cpdip/model/euler_lagrange.hpp"
#include "cpdip/numerics/rk4.hpp"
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
