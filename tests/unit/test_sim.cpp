// The sampled-data simulator and each piece of the signal chain, against the
// exact discrete-time linear solution, RK4's order, eq 32's response,
// statistics, and the paper's experiments.

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include "cpdip/control/design.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/model/euler_lagrange.hpp"
#include "cpdip/numerics/dopri.hpp"
#include "cpdip/numerics/linear_response.hpp"
#include "cpdip/numerics/rk4.hpp"
#include "cpdip/numerics/sincos.hpp"
#include "cpdip/paper/presets.hpp"
#include "cpdip/plant/actuator.hpp"
#include "cpdip/plant/derivatives.hpp"
#include "cpdip/plant/simulated_plant.hpp"
#include "cpdip/sim/simulator.hpp"
#include "test_support.hpp"

namespace cpdip {
namespace {

using testing::kEps;
using testing::kPi;

TEST(Simulator, SmallIdealLoopFollowsTheExactDiscreteLinearSolution) {
  SimulationConfig c = Preset("fig6");
  c.ideal = true;
  c.duration_s = 3.0;
  c.x0 << 0.0, 1e-5, -1e-5, 0.0, 0.0, 0.0;
  const SimulationResult r = Simulate(c);
  ASSERT_FALSE(r.fell);
  // x_{k+1} = Phi x_k + Gamma u_k, u_k = -K x_k (zero-order hold, matrix exponential)
  const Linearization lin = EulerLagrangeModel(c.rig).Linearize(Equilibrium::kUpright);
  const ZeroOrderHold d = DiscretizeZoh(lin.A, lin.B, c.controller.period_s);
  Eigen::VectorXd x = c.x0;
  double worst = 0.0, peak = 0.0;
  for (const Sample& s : r.trajectory) {
    worst = std::max(worst, (s.x - x).cwiseAbs().maxCoeff());
    peak = std::max(peak, x.cwiseAbs().maxCoeff());
    const double u = -(c.controller.K * x)(0, 0);
    EXPECT_NEAR(s.u, u, 1e-9 * (1 + std::abs(u)));
    x = d.Phi * x + d.Gamma * u;
  }
  // the nonlinear terms are O(|x|^2) ~ 1e-10 of |x| ~ 1e-5, RK4's error at
  // h = 0.25 ms against the fastest pole (-58/s) is ~1e-11 relative: 1e-6
  // relative to the largest state (a rate of ~1e-3) leaves a wide margin
  EXPECT_LT(worst, 1e-6 * peak);
}

TEST(Simulator, Rk4ErrorFallsAsTheFourthPower) {
  SimulationConfig c = Preset("fig6");
  c.ideal = true;
  c.duration_s = 1.0;
  c.x0 << 0.0, 0.1, -0.1, 0.0, 0.0, 0.0;
  const auto final_state = [&](int substeps) {
    SimulationConfig k = c;
    k.substeps = substeps;
    return Simulate(k).trajectory.back().x;
  };
  const State reference = final_state(256);
  const double e2 = (final_state(2) - reference).norm(), e4 = (final_state(4) - reference).norm(),
               e8 = (final_state(8) - reference).norm();
  // halving h divides the global error by 2^4 = 16 (12..20 allows the next term)
  EXPECT_GT(e2 / e4, 12.0);
  EXPECT_LT(e2 / e4, 20.0);
  EXPECT_GT(e4 / e8, 12.0);
  EXPECT_LT(e4 / e8, 20.0);
}

TEST(SignalChain, EncoderReadingsAreMultiplesOfTheResolution) {
  const EncoderParams p = DefaultRig().encoders;
  const Encoder e1 = Encoder::Link(p, p.link1_counts_per_rev);
  EXPECT_DOUBLE_EQ(e1.resolution(), 2 * kPi / 4000.0);  // 1000 lines, x4 quadrature
  EXPECT_DOUBLE_EQ(Encoder::Cart(p).resolution(), 0.05 / 4096.0);
  EncoderParams single = p;
  single.quadrature = false;
  EXPECT_DOUBLE_EQ(Encoder::Link(single, 3000).resolution(), 2 * kPi / 3000.0);
  for (double v = -0.7; v < 0.7; v += 0.0123) {
    const double y = e1.Read(v);
    const double counts = y / e1.resolution();
    EXPECT_NEAR(counts, std::round(counts), 1e-9);  // a whole number of counts
    EXPECT_LE(y, v);                                // floor: never ahead of the edge
    EXPECT_GT(y, v - e1.resolution() * (1 + 1e-12));
  }
}

TEST(SignalChain, DerivativeFilterMatchesEq32WithinTustinsWarp) {
  const double ts = 1e-3, zeta = 0.9;
  for (double fc : {10.0, 50.0}) {
    const DerivativeFilter f(fc, zeta, ts);
    const double wc = 2 * kPi * fc;
    const auto h = [&](double w) {  // eq 32
      const std::complex<double> s(0.0, w);
      return wc * wc * s / (s * s + 2 * zeta * wc * s + wc * wc);
    };
    for (double hz : {0.5, 2.0, 10.0, 50.0, 200.0}) {
      const double w = 2 * kPi * hz;
      // Tustin: exactly eq 32 at the warped frequency (2/T) tan(wT/2)
      const double warped = 2 / ts * std::tan(w * ts / 2);
      EXPECT_LT(std::abs(f.Response(w) - h(warped)), 1e-12 * std::abs(h(warped))) << hz;
      // and close to eq 32 itself: the warp moves the frequency by (wT)^2/12
      const double warp = std::pow(w * ts, 2) / 12.0;
      EXPECT_LT(std::abs(f.Response(w) - h(w)), 4 * warp * std::abs(h(w)) + 1e-12) << hz;
    }
  }
}

TEST(SignalChain, DerivativeFilterReadsRestAsZeroAndARampAsItsSlope) {
  DerivativeFilter f(10.0, 0.9, 1e-3);
  f.Reset(0.3);
  for (int k = 0; k < 100; ++k) EXPECT_EQ(f.Step(0.3), 0.0);  // b0 + b2 = 0 exactly
  double y = 0.0;
  for (int k = 0; k < 2000; ++k) y = f.Step(0.3 + 0.5 * k * 1e-3);
  EXPECT_NEAR(y, 0.5, 1e-9);  // unit DC gain of the derivative; transient e^-113 gone
}

TEST(SignalChain, NoiseHasTheSetVarianceAndRepeatsBitForBit) {
  GaussianNoise a(99), b(99), c(100);
  const int n = 100000;
  const double var = 1e-5;
  double sum = 0, sum2 = 0;
  bool differs = false;
  for (int k = 0; k < n; ++k) {
    const double x = a.Sample(var);
    EXPECT_EQ(x, b.Sample(var));  // same seed: the same sequence, bit for bit
    differs = differs || x != c.Sample(var);
    sum += x;
    sum2 += x * x;
  }
  EXPECT_TRUE(differs);
  const double mean = sum / n, sample_var = sum2 / n - mean * mean;
  // 5 standard errors: sigma/sqrt(n) for the mean, var sqrt(2/n) for the variance
  EXPECT_LT(std::abs(mean), 5 * std::sqrt(var / n));
  EXPECT_LT(std::abs(sample_var - var), 5 * var * std::sqrt(2.0 / n));
  EXPECT_EQ(a.Sample(0.0), 0.0);
}

TEST(SignalChain, SaturationHoldsAndTheActuatorLaws) {
  // the controller's +-10 V limit: a command of +-25 V and one of 3 V
  ControllerParams p = ControllerParams::FromRig(DefaultRig());
  p.K << 1.0, 0, 0, 0, 0, 0;
  Controller ctl(p);
  const auto command = [&ctl](double x) {
    Measurement m;
    m.positions << x, 0.0, 0.0;
    ctl.Reset(m);
    return ctl.Step(m).u_v;
  };
  EXPECT_EQ(command(-25.0), 10.0);
  EXPECT_EQ(command(25.0), -10.0);
  EXPECT_EQ(command(-3.0), 3.0);
  const Actuator act{DefaultRig().actuator};
  EXPECT_EQ(act.Force(3.0, 0.7), 3.0);  // 1 N per V, the speed does not matter
  ActuatorParams speed = DefaultRig().actuator;
  speed.model = ActuatorModel::kSpeed;
  EXPECT_DOUBLE_EQ(Actuator{speed}.Force(2.0, 0.05), 30.0 * (0.1 * 2.0 - 0.05));
  // in a run that saturates (fig7: the cart noise), the command never passes 10 V
  const SimulationResult r = Simulate(Preset("fig7"));
  EXPECT_GT(r.summary.saturated_fraction, 0.0);
  for (const Sample& s : r.trajectory) EXPECT_LE(std::abs(s.u), 10.0);
}

TEST(SignalChain, DisturbancesAreWhereTheScenarioPutsThem) {
  TestSignal d;
  d.impulse_amplitude_v = 1.0;
  // in whole periods of 1 ms: on for periods 2000..2199, 6000..6199, ...
  const TestSignal::Periods p = d.InPeriods(1e-3);
  EXPECT_EQ(p.start, 2000);
  EXPECT_EQ(p.period, 4000);
  EXPECT_EQ(p.width, 200);
  const auto on = [&](std::int64_t k) { return TestSignal::VoltageAt(k, p, 1.0); };
  EXPECT_EQ(on(1999), 0.0);
  EXPECT_EQ(on(2000), 1.0);
  EXPECT_EQ(on(2199), 1.0);
  EXPECT_EQ(on(2200), 0.0);
  EXPECT_EQ(on(6100), 1.0);  // every 4 s
  // every impulse exactly 200 periods wide, to the 20 s of fig8 and beyond
  int width = 0;
  for (std::int64_t k = 18000; k < 22000; ++k) width += on(k) == 1.0 ? 1 : 0;
  EXPECT_EQ(width, 200);
  EXPECT_EQ(TestSignal::VoltageAt(5000, p, 0.0), 0.0);  // no amplitude: none
  ForcePulse f;
  f.force_n = 5.0;
  EXPECT_EQ(f.ForceAt(1.05), 5.0);
  EXPECT_EQ(f.ForceAt(1.2), 0.0);
}

TEST(Presets, ThePapersExperimentsStayBalancedWithEq31Gains) {
  for (const char* name : {"fig6", "fig7", "fig8"}) {
    const SimulationResult r = Simulate(Preset(name));
    EXPECT_FALSE(r.fell) << name << ": " << r.fell_reason;
    EXPECT_EQ(r.trajectory.size(), 20001u) << name;
    // balanced within a few degrees, as in Figs 6-8 (the paper: within 2.5 deg)
    EXPECT_LT(std::max(std::abs(r.summary.th1_min), std::abs(r.summary.th1_max)), 5 * kPi / 180);
    EXPECT_LT(std::max(std::abs(r.summary.th2_min), std::abs(r.summary.th2_max)), 5 * kPi / 180);
  }
}

TEST(Presets, LiteralFig7NoiseFallsAsErratum11Says) {
  const SimulationResult r = Simulate(Preset("fig7-literal"));
  EXPECT_TRUE(r.fell);
  EXPECT_LT(*r.fell_at_s, 1.0);  // docs/paper.md: within about 0.4 s
  EXPECT_GT(r.summary.saturated_fraction, 0.5);
}

TEST(Presets, SeededRunsRepeatExactly) {
  const SimulationResult a = Simulate(Preset("fig7")), b = Simulate(Preset("fig7"));
  ASSERT_EQ(a.trajectory.size(), b.trajectory.size());
  for (std::size_t k = 0; k < a.trajectory.size(); ++k) {
    ASSERT_EQ(a.trajectory[k].x, b.trajectory[k].x) << k;
    ASSERT_EQ(a.trajectory[k].measured, b.trajectory[k].measured) << k;
  }
  SimulationConfig other = Preset("fig7");
  other.seed = 2;
  EXPECT_NE(Simulate(other).trajectory[5].measured, a.trajectory[5].measured);
}

TEST(Simulator, BatchGivesTheSerialResultsOnAnyNumberOfThreads) {
  std::vector<SimulationConfig> configs;
  for (int i = 0; i < 6; ++i) {
    SimulationConfig c = Preset("fig7");
    c.duration_s = 1.0;
    c.seed = static_cast<std::uint64_t>(i);
    configs.push_back(c);
  }
  const auto one = SimulateBatch(configs, 1), two = SimulateBatch(configs, 2);
  for (std::size_t i = 0; i < configs.size(); ++i) {
    EXPECT_EQ(one[i].trajectory.back().x, two[i].trajectory.back().x);
    EXPECT_EQ(one[i].trajectory.back().x, Simulate(configs[i]).trajectory.back().x);
  }
}

// SimulateBatch runs constant-force EL RK4 configurations (ideal ones, and the
// force-mode rig with its signal chain) in lockstep groups, one run per SIMD lane; each
// must come out bit for bit as Simulate gives it alone, and as the plain RK4
// loop of the issue's --ideal definition (Rk4Step, u = -K (x - x_ref) held
// over 4 sub-steps) gives it: the same expressions in the same order, so
// equality is exact, not within a tolerance. The law's sum is written out in
// the order the controller documents (Controller::Law), which is also the
// order of Eigen's SSE2 dot product the law was first written with.
TEST(Simulator, LockstepBatchEqualsSingleRunsAndThePlainRk4LoopExactly) {
  std::vector<SimulationConfig> configs;
  for (int i = 0; i < 11; ++i) {
    SimulationConfig c = Preset("fig6");
    c.ideal = true;
    c.duration_s = 0.5 + 0.1 * i;       // lanes end at different samples
    c.substeps = (i % 3 == 0) ? 8 : 4;  // two lockstep groups by sub-steps
    c.x0 << 0.01 * i, 0.02 - 0.004 * i, 0.01, 0.0, 0.1, 0.0;
    if (i == 5) c.x0[1] = 0.6;  // falls inside its group
    if (i == 7) c.controller.x_ref[0] = 0.05;
    configs.push_back(c);
  }
  SimulationConfig bm = configs[1];
  bm.plant = PlantForm::kBraytonMoser;  // not lockstep: runs alone
  configs.push_back(bm);
  SimulationConfig noisy = Preset("fig7");
  noisy.duration_s = 0.5;
  configs.push_back(noisy);

  const std::vector<SimulationResult> batch = SimulateBatch(configs, 2);
  ASSERT_EQ(batch.size(), configs.size());
  int falls = 0;
  for (std::size_t i = 0; i < configs.size(); ++i) {
    const SimulationResult one = Simulate(configs[i]);
    EXPECT_EQ(batch[i].fell, one.fell) << i;
    EXPECT_EQ(batch[i].fell_at_s, one.fell_at_s) << i;
    EXPECT_EQ(batch[i].summary.samples, one.summary.samples) << i;
    EXPECT_EQ(batch[i].summary.th1_max, one.summary.th1_max) << i;
    EXPECT_EQ(batch[i].summary.u_rms, one.summary.u_rms) << i;
    ASSERT_EQ(batch[i].trajectory.size(), one.trajectory.size()) << i;
    for (std::size_t k = 0; k < one.trajectory.size(); ++k) {
      ASSERT_EQ(batch[i].trajectory[k].x, one.trajectory[k].x) << i << " sample " << k;
    }
    falls += one.fell ? 1 : 0;
  }
  EXPECT_EQ(falls, 1);  // configuration 5, so a group really lost a lane mid-run

  // the plain loop, for a configuration of each sub-step count, sample by
  // sample: exactly, by the model's constant-force step (the one the plant
  // and the SIMD lanes take: sin and cos shifted within a step), and by the
  // generic Rk4Step over Derivative (sin and cos at every stage) to 1e-12:
  // the shift and SLEEF's sin/cos differ by an ULP or two per stage, and the
  // balanced closed loop does not amplify it (the runs here last <= 1.5 s)
  for (std::size_t i : {std::size_t{0}, std::size_t{7}}) {
    const SimulationConfig& c = configs[i];
    const EulerLagrangeModel el(c.rig);
    State x = c.x0, xg = c.x0;
    const long steps = std::lround(c.duration_s / c.controller.period_s);
    ASSERT_EQ(batch[i].trajectory.size(), static_cast<std::size_t>(steps) + 1) << i;
    const auto law = [&](const State& z) {
      const auto& kk = c.controller.K;
      const State d = z - c.controller.x_ref;
      return -(((kk[4] * d[4] + kk[2] * d[2]) + kk[0] * d[0]) +
               ((kk[5] * d[5] + kk[3] * d[3]) + kk[1] * d[1]));
    };
    const double h = c.controller.period_s / c.substeps;
    // sin and cos carried from step to step as the plant carries them, from
    // the first SLEEF call on
    EulerLagrangeModel::Trig t;
    SinCos2(x[1], x[2], t.s1, t.c1, t.s2, t.c2);
    for (long k = 0; k < steps; ++k) {
      ASSERT_EQ(batch[i].trajectory[static_cast<std::size_t>(k)].x, x) << i << " sample " << k;
      ASSERT_LT((xg - x).cwiseAbs().maxCoeff(), 1e-12) << i << " sample " << k;
      const double u = law(x), ug = law(xg);
      EXPECT_EQ(batch[i].trajectory[static_cast<std::size_t>(k)].u, u);
      const auto f = [&](const State& z) { return el.Derivative(z, ug); };
      for (int j = 0; j < c.substeps; ++j) {
        x = el.Rk4StepConstantForce(x, u, h, t, j == 0);  // anchored once a period
        xg = Rk4Step(f, xg, h);
      }
    }
    EXPECT_EQ(batch[i].trajectory.back().x, x) << i;
  }
}

// The constant-force step's shifted sin and cos against the direct ones,
// for increments up to the limit and past it (where it takes SLEEF's): each
// stage's trig within 4 ULP of 1, so one step within 1e-15 relative of the
// generic RK4 over Derivative.
TEST(Simulator, ShiftedTrigStepIsTheGenericRk4ToRounding) {
  const EulerLagrangeModel el(DefaultRig());
  std::mt19937_64 gen(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (double rate : {0.5, 20.0, 150.0, 400.0}) {  // 400 rad/s passes kTrigShiftLimit
    for (int n = 0; n < 200; ++n) {
      State x;
      x << u(gen), 3.0 * u(gen), 3.0 * u(gen), u(gen), rate * u(gen), rate * u(gen);
      const double f = 5.0 * u(gen), h = 2.5e-4;
      const State a = el.Rk4StepConstantForce(x, f, h);
      const State b = Rk4Step([&](const State& z) { return el.Derivative(z, f); }, x, h);
      const double scale = std::max(1.0, b.cwiseAbs().maxCoeff());
      EXPECT_LT((a - b).cwiseAbs().maxCoeff(), 1e-15 * scale * (1.0 + rate * rate * h))
          << "rate " << rate;
    }
  }
}

// The sin and cos that the constant-force step carries to the next are
// shifted by the step's increment from a base: SLEEF's sin/cos of the step's
// start when the step anchors, else the carried values. Against glibc's of
// the new angles, one shift from an exact base is within 1 ULP (SLEEF) +
// 1 ULP (glibc) + the shift's rounding (its products and sum, under 2 ULP of
// 1) + its truncation (under 1e-18 within kTrigShiftLimit): 4 ULP. Each
// further shift from carried values adds its rounding, 2 ULP, and carries
// the error it was given (a rotation: |cos d| <= 1, sin d small). Anchored
// every step, then, 4 ULP; every 4th step, as the plant and the lanes
// anchor a period of 4 sub-steps, 4 + 3 x 2 = 10 ULP; never anchored, the
// error grows from step to step, and passes 10 ULP over this swing.
TEST(Simulator, CarriedTrigStaysWithinAFewUlpWhenAnchoredEachPeriod) {
  const EulerLagrangeModel el(DefaultRig());
  // the worst error over 40 000 steps of a fast swing, anchored every k-th
  // step (k = 0: never), and the fastest rate seen
  const auto swing = [&](int every) {
    State x;
    x << 0.0, 2.5, -1.0, 0.0, 0.0, 3.0;  // swings through the bottom: rates to 77 rad/s
    EulerLagrangeModel::Trig t;
    SinCos2(x[1], x[2], t.s1, t.c1, t.s2, t.c2);
    double worst = 0.0, fastest = 0.0;
    for (int n = 0; n < 40000; ++n) {
      const double f = 2.0 * std::sin(1e-3 * n);  // a force that varies between steps
      x = el.Rk4StepConstantForce(x, f, 2.5e-4, t, every > 0 && n % every == 0);
      EXPECT_TRUE(x.allFinite()) << n;
      worst = std::max({worst, std::abs(t.s1 - std::sin(x[1])), std::abs(t.c1 - std::cos(x[1])),
                        std::abs(t.s2 - std::sin(x[2])), std::abs(t.c2 - std::cos(x[2]))});
      fastest = std::max({fastest, std::abs(x[4]), std::abs(x[5])});
    }
    return std::pair{worst, fastest};
  };
  const auto [each, fastest] = swing(1);
  EXPECT_LE(each, 4.0 * kEps);
  EXPECT_GT(fastest, 10.0);  // the increments were not all tiny
  EXPECT_LE(swing(4).first, 10.0 * kEps);
  EXPECT_GT(swing(0).first, 10.0 * kEps);  // so the bounds above can fail
}

TEST(Simulator, BraytonMoserPlantGivesTheSameRun) {
  // ideal loop: no encoder can turn a round-off difference into a count
  SimulationConfig c = Preset("fig6");
  c.ideal = true;
  c.duration_s = 4.0;
  c.x0 << 0.05, 0.1, -0.1, 0.0, 0.0, 0.0;
  const SimulationResult el = Simulate(c);
  c.plant = PlantForm::kBraytonMoser;
  const SimulationResult bm = Simulate(c);
  ASSERT_EQ(el.trajectory.size(), bm.trajectory.size());
  double worst = 0.0;
  for (std::size_t k = 0; k < el.trajectory.size(); ++k) {
    worst = std::max(worst, (el.trajectory[k].x - bm.trajectory[k].x).cwiseAbs().maxCoeff());
  }
  // the BM form differs by the virtual capacitor's force -x/C1 (5e-11 N) and
  // round-off, both damped by the stable closed loop: far below 1e-8
  EXPECT_LT(worst, 1e-8);
}

TEST(Simulator, BadConfigurationsAreRefused) {
  const auto refused = [](SimulationConfig c, const char* expect) {
    try {
      Simulate(c);
    } catch (const InputError& e) {
      return std::string(e.what()).find(expect) != std::string::npos;
    }
    return false;
  };
  SimulationConfig c = Preset("fig6");
  c.duration_s = -1;
  EXPECT_TRUE(refused(c, "duration"));
  c = Preset("fig6");
  c.substeps = 0;
  EXPECT_TRUE(refused(c, "substeps"));
  c = Preset("fig6");
  c.x0[1] = std::nan("");
  EXPECT_TRUE(refused(c, "finite"));
  c = Preset("fig6");
  c.noise_variance[0] = -1;
  EXPECT_TRUE(refused(c, "noise"));
  c = Preset("fig6");
  c.controller.period_s = 0;
  EXPECT_TRUE(refused(c, "sample period"));
  EXPECT_THROW(Preset("fig9"), InputError);
}

TEST(Simulator, AFallEndsTheRunWithATimeNotNan) {
  SimulationConfig c = Preset("fig6");
  c.controller.K.setZero();  // no control: the links fall
  const SimulationResult r = Simulate(c);
  ASSERT_TRUE(r.fell);
  EXPECT_GT(*r.fell_at_s, 0.1);
  EXPECT_LT(*r.fell_at_s, 3.0);
  for (const Sample& s : r.trajectory) EXPECT_TRUE(s.x.allFinite());
  EXPECT_NE(r.fell_reason.find("limit"), std::string::npos);
}

}  // namespace
}  // namespace cpdip

namespace cpdip {
namespace {

TEST(Dopri, HarmonicOscillatorToItsTolerance) {
  // x'' = -x from (1, 0): x(t) = cos t, exactly
  using V = Eigen::Vector2d;
  const auto f = [](const V& s) { return V(s[1], -s[0]); };
  DopriStats stats;
  DopriOptions o;
  o.rtol = 1e-11;
  o.atol = 1e-13;
  const V x = DopriIntegrate(f, V(1.0, 0.0), 10.0, o, &stats);
  // the global error of a local-error controller grows over ~1.6 periods to a
  // few hundred times the tolerance at most
  EXPECT_NEAR(x[0], std::cos(10.0), 1e-8);
  EXPECT_NEAR(x[1], -std::sin(10.0), 1e-8);
  EXPECT_GT(stats.accepted, 10);
}

TEST(Dopri, FourRk4SubstepsAreAccurateAgainstTheAdaptiveReference) {
  // the accuracy check the adaptive integrator is for: the default loop
  // (RK4, 4 sub-steps at 1 ms) against Dormand-Prince at rtol 1e-10
  SimulationConfig c = Preset("fig8");
  c.duration_s = 2.0;
  c.ideal = true;  // no encoder can round a tiny difference to a whole count
  c.x0 << 0.0, 0.1, -0.1, 0.0, 0.0, 0.0;
  const SimulationResult rk4 = Simulate(c);
  c.integrator = Integrator::kDormandPrince;
  const SimulationResult dp = Simulate(c);
  double worst = 0.0;
  for (std::size_t k = 0; k < rk4.trajectory.size(); ++k) {
    worst = std::max(worst, (rk4.trajectory[k].x - dp.trajectory[k].x).cwiseAbs().maxCoeff());
  }
  // RK4's global error at h = 0.25 ms: ~(h lambda)^4 / 120 per unit time with
  // |lambda| <= 60/s: 1e-9 on rates of ~1 rad/s; 1e-7 bounds it
  EXPECT_LT(worst, 1e-7);
}

}  // namespace
}  // namespace cpdip

#include <sstream>

#include "cpdip/io/trajectory_file.hpp"

namespace cpdip {
namespace {

TEST(TrajectoryCsv, EverySampleReadsBackExactly) {
  SimulationConfig c = Preset("fig7");
  c.duration_s = 0.2;
  const SimulationResult r = Simulate(c);
  std::istringstream in(FormatTrajectoryCsv(r.trajectory));
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, TrajectoryCsvHeader());
  std::size_t k = 0;
  while (std::getline(in, line)) {
    std::vector<double> v;
    std::stringstream row(line);
    for (std::string cell; std::getline(row, cell, ',');) v.push_back(std::stod(cell));
    ASSERT_EQ(v.size(), 17u);
    ASSERT_LT(k, r.trajectory.size());
    const Sample& s = r.trajectory[k++];
    // 17 significant digits read back to the same double (the time has 6 decimals)
    EXPECT_NEAR(v[0], s.t, 5e-7);
    for (int i = 0; i < 6; ++i) EXPECT_EQ(v[1 + i], s.x[i]);
    EXPECT_EQ(v[7], s.u);
    for (int i = 0; i < 3; ++i) EXPECT_EQ(v[8 + i], s.measured[i]);
    for (int i = 0; i < 6; ++i) EXPECT_EQ(v[11 + i], s.estimated[i]);
  }
  EXPECT_EQ(k, r.trajectory.size());
}

// the live view's hook: an observer sees every period as the recorder keeps
// it, in order, and changes nothing (the result equals the run without one)
TEST(Simulator, AnObserverSeesEveryPeriodAndChangesNothing) {
  SimulationConfig c = Preset("fig8");
  c.duration_s = 2.0;
  const SimulationResult plain = Simulate(c);
  std::vector<PeriodView> seen;
  const SimulationResult observed = Simulate(c, [&](const PeriodView& v) { seen.push_back(v); });
  ASSERT_EQ(seen.size(), plain.trajectory.size());
  ASSERT_EQ(observed.trajectory.size(), plain.trajectory.size());
  for (std::size_t i = 0; i < seen.size(); ++i) {
    const Sample& s = plain.trajectory[i];
    ASSERT_EQ(seen[i].k, static_cast<long>(i));
    ASSERT_EQ(seen[i].t, s.t);
    ASSERT_EQ(seen[i].x, s.x);
    ASSERT_EQ(seen[i].u, s.u);
    ASSERT_EQ(seen[i].measured, s.measured);
    ASSERT_EQ(seen[i].estimate, s.estimated);
    ASSERT_EQ(observed.trajectory[i].x, s.x);
    ASSERT_NE(seen[i].supervisor, SupervisorState::kTripped);
  }
  EXPECT_EQ(seen.back().supervisor, SupervisorState::kRunning);
  EXPECT_EQ(observed.summary.u_rms, plain.summary.u_rms);
}

// The speed-mode drive, on a cart whose links weigh next to nothing (1e-9
// kg: their pull on the cart is below 1e-8 N), hanging at rest, undamped
SimulationConfig SpeedServoCart(double gain, double limit) {
  SimulationConfig c = Preset("fig6");
  c.rig.link1.mass_kg = 1e-9;
  c.rig.link2.mass_kg = 1e-9;
  // no joint dampers: on links this light they would be stiff beyond RK4's reach
  c.rig.link1.friction_n_m_s_per_rad = 0.0;
  c.rig.link2.friction_n_m_s_per_rad = 0.0;
  c.rig.actuator.model = ActuatorModel::kSpeed;
  c.rig.actuator.speed_per_volt = 0.1;
  c.rig.actuator.speed_loop_gain = gain;
  c.rig.actuator.force_limit_n = limit;
  c.x0 << 0.0, std::numbers::pi, 0.0, 0.0, 0.0, 0.0;
  c.noise_variance.setZero();
  return c;
}

// a step of the command: the cart's speed is the first-order response of the
// velocity loop, M v' = Kv (spv u - v) - c v: final value Kv spv u / (Kv + c),
// time constant M / (Kv + c)
TEST(SpeedServo, AStepGivesTheFirstOrderResponseOfTheVelocityLoop) {
  const SimulationConfig c = SpeedServoCart(30.0, 1e6);
  SimulatedPlant plant(EffectivePlantParams(c), c.x0);
  const double u = 2.0, kv = 30.0, visc = c.rig.cart.friction_n_s_per_m;
  const double m = c.rig.cart.mass_kg + 2e-9;
  const double final_v = kv * 0.1 * u / (kv + visc), tau = m / (kv + visc);
  plant.Write(u);
  for (int k = 1; k <= 300; ++k) {
    plant.Advance(1e-3);
    const double t = 1e-3 * k;
    const double want = final_v * (1.0 - std::exp(-t / tau));
    // RK4 at 0.25 ms on tau = 36 ms: ~1e-9 relative; the links' 1e-9 kg
    // move the answer by ~1e-9 relative too
    ASSERT_NEAR(plant.state()[3], want, 1e-7 * final_v) << "t = " << t;
  }
  EXPECT_NEAR(tau, 0.0365, 1e-4);  // 1.095 kg / 30 N s/m: a 4.4 Hz loop
}

// with a force limit below what the loop asks, the cart accelerates at the
// limit: M v' = F_max - c v, v = (F_max / c)(1 - exp(-c t / M))
TEST(SpeedServo, AtItsForceLimitTheCartAcceleratesAtTheLimit) {
  const double limit = 2.0;
  const SimulationConfig c = SpeedServoCart(1e4, limit);
  SimulatedPlant plant(EffectivePlantParams(c), c.x0);
  const double visc = c.rig.cart.friction_n_s_per_m, m = c.rig.cart.mass_kg + 2e-9;
  plant.Write(2.0);  // asks for 0.2 m/s at once: 2000 N
  for (int k = 1; k <= 50; ++k) {
    plant.Advance(1e-3);
    const double t = 1e-3 * k;
    const double want = limit / visc * (1.0 - std::exp(-visc * t / m));
    // a constant force: RK4 is exact to rounding on this first-order law
    ASSERT_NEAR(plant.state()[3], want, 1e-9) << "t = " << t;
  }
  EXPECT_LT(plant.state()[3], 0.2);  // still short of the commanded speed at 50 ms
}

// the design model with the drive folded in equals central differences of
// the nonlinear model driven through the drive's law, about upright
TEST(SpeedServo, TheDesignModelOfTheSpeedDriveIsTheLinearisationThroughTheDrive) {
  Rig rig = DefaultRig();
  rig.actuator.model = ActuatorModel::kSpeed;
  const DesignModel m = WithDrive(MakeDesignModel(rig, "el"), rig.actuator, ActuatorModel::kSpeed);
  const EulerLagrangeModel el(rig);
  const Actuator drive{rig.actuator};
  const auto f = [&](const State& x, double u) { return el.Derivative(x, drive.Force(u, x[3])); };
  const double h = 1e-6;
  for (int j = 0; j < 6; ++j) {
    State a = State::Zero(), b = State::Zero();
    a[j] = h;
    b[j] = -h;
    const State col = (f(a, 0.0) - f(b, 0.0)) / (2 * h);
    // central differences: truncation h^2 |f'''| ~ 1e-10, rounding 1e-16 |f| / h ~ 1e-8
    for (int i = 0; i < 6; ++i) EXPECT_NEAR(m.A(i, j), col[i], 1e-6) << i << "," << j;
  }
  const State du = (f(State::Zero(), h) - f(State::Zero(), -h)) / (2 * h);
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(m.B(i, 0), du[i], 1e-6) << i;
  EXPECT_EQ(m.name, "el+speed");
  // the force mode only scales the input
  const DesignModel force =
      WithDrive(MakeDesignModel(rig, "el"), rig.actuator, ActuatorModel::kForce);
  EXPECT_EQ(force.A, MakeDesignModel(rig, "el").A);
}

// A block on a rail (the links weigh 1e-9 kg) under a ramp force, 10 N/s in
// 1 ms steps through the 1 N/V drive, with Fc = 1 N and Fs = 1.5 N and no
// viscous friction: it stays where it is until the force passes the static
// limit, then m v' = F - Fc (the force constant over each period)
TEST(RailFriction, ABlockUnderARampForceStartsWhenTheForcePassesTheStaticLimit) {
  SimulationConfig c = SpeedServoCart(30.0, 1e6);
  c.rig.actuator.model = ActuatorModel::kForce;
  c.rig.cart.friction_n_s_per_m = 0.0;
  c.rig.cart.coulomb_friction_n = 1.0;
  c.rig.cart.static_friction_n = 1.5;
  SimulatedPlant plant(EffectivePlantParams(c), c.x0);
  const double m = c.rig.cart.mass_kg + 2e-9, ts = 1e-3;
  double v = 0.0, x = 0.0;
  int started = -1;
  for (int k = 0; k < 400; ++k) {
    const double f = 0.01 * k;  // N over period k
    plant.Write(f);
    if (started < 0 && f > 1.5) started = k;
    if (started >= 0) {
      const double a = (f - 1.0) / m;
      x += v * ts + 0.5 * a * ts * ts;
      v += a * ts;
    }
    plant.Advance(ts);
    // the links' 1e-9 kg pull on the cart moves it by ~1e-9 relative
    ASSERT_NEAR(plant.state()[3], v, 1e-8) << "period " << k;
    ASSERT_NEAR(plant.state()[0], x, 1e-8) << "period " << k;
    if (started < 0) {
      ASSERT_EQ(plant.state()[0], 0.0) << "stuck, period " << k;
    }
  }
  EXPECT_EQ(started, 151);  // 1.51 N is the first force past 1.5 N
}

// a cart sliding at 0.5 m/s with no force stops where Coulomb friction stops
// it, x = m v0^2 / (2 Fc) at t = m v0 / Fc, and stays there: no chatter
TEST(RailFriction, ASlidingCartStopsAndStays) {
  SimulationConfig c = SpeedServoCart(30.0, 1e6);
  c.rig.actuator.model = ActuatorModel::kForce;
  c.rig.cart.friction_n_s_per_m = 0.0;
  c.rig.cart.coulomb_friction_n = 2.0;
  c.x0[3] = 0.5;
  SimulatedPlant plant(EffectivePlantParams(c), c.x0);
  const double m = c.rig.cart.mass_kg + 2e-9;
  const double t_stop = m * 0.5 / 2.0, x_stop = m * 0.25 / 4.0;
  plant.Write(0.0);
  double x_after = 0.0;
  for (int k = 1; k <= 600; ++k) {
    plant.Advance(1e-3);
    const double t = 1e-3 * k;
    if (t < t_stop - 1e-3) {
      ASSERT_NEAR(plant.state()[3], 0.5 - 2.0 / m * t, 1e-8) << "t = " << t;
    } else if (t > t_stop + 1e-3) {
      ASSERT_EQ(plant.state()[3], 0.0) << "t = " << t;
      if (x_after == 0.0) x_after = plant.state()[0];
      ASSERT_EQ(plant.state()[0], x_after) << "t = " << t;
    }
  }
  // the sub-step that passes the stop ends at rest; its constant deceleration
  // a = Fc/m carried past the stop moves x back by at most a h^2 / 2 = 6e-8 m
  // (h = 0.25 ms)
  EXPECT_NEAR(x_after, x_stop, 1e-7);
}

// the rail is the rig's (rail.half_travel) unless the scenario sets limits.rail
TEST(Simulator, TheRailIsTheRigsHalfTravelUnlessTheScenarioSetsOne) {
  SimulationConfig c = Preset("fig6");
  c.rig.rail.half_travel_m = 0.2;
  c.x0 = State{0.25, 0, 0, 0, 0, 0};  // beyond 0.2 m from the first period
  c.duration_s = 0.1;
  EXPECT_EQ(EffectiveRailLimit(c), 0.2);
  const SimulationResult r = Simulate(c);
  ASSERT_TRUE(r.fell);
  EXPECT_NE(r.fell_reason.find("left the rail (+-0.2 m)"), std::string::npos) << r.fell_reason;
  c.rail_limit_m = 0.3;  // the scenario's limit wins
  EXPECT_EQ(EffectiveRailLimit(c), 0.3);
  const SimulationResult kept = Simulate(c);
  EXPECT_FALSE(kept.fell) << kept.fell_reason;
  // and the supervisor's automatic cart travel follows it (2 x the rail)
  EXPECT_EQ(EffectiveSupervisorLimits(c).cart_travel_m, 0.6);
}

}  // namespace
}  // namespace cpdip

namespace cpdip {
namespace {

// Derivatives (the batch's SIMD lanes, the Python module's vectorised
// derivative) against Derivative state by state: the same expressions in the
// same order and SinCos2's SLEEF function, so equal bit for bit, on one
// thread and split over threads, with a tail that fills part of a kernel
// call, one force for all and one each; a non-finite input is reported.
// (Named Lockstep*: the simd.* tests run it capped at AVX2 and SSE2 too.)
TEST(Simulator, LockstepDerivativesEqualDerivativeExactly) {
  const EulerLagrangeModel model(DefaultRig());
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-4.0, 4.0);
  for (const std::size_t n :
       {std::size_t{1}, std::size_t{15}, std::size_t{16}, std::size_t{33}, std::size_t{20011}}) {
    std::vector<double> x(6 * n), f(n), out(6 * n), out_one(6 * n);
    for (double& v : x) v = u(rng);
    for (double& v : f) v = u(rng);
    for (const int threads : {1, 3}) {
      ASSERT_TRUE(Derivatives(model, x.data(), f.data(), 1, out.data(), n, threads));
      const double one = 2.5;
      ASSERT_TRUE(Derivatives(model, x.data(), &one, 0, out_one.data(), n, threads));
      for (std::size_t i = 0; i < n; ++i) {
        const State s = Eigen::Map<const State>(x.data() + 6 * i);
        ASSERT_EQ(Eigen::Map<const State>(out.data() + 6 * i), model.Derivative(s, f[i]))
            << n << " " << i;
        ASSERT_EQ(Eigen::Map<const State>(out_one.data() + 6 * i), model.Derivative(s, one))
            << n << " " << i;
      }
    }
    x[6 * (n - 1) + 4] = std::numeric_limits<double>::quiet_NaN();
    EXPECT_FALSE(Derivatives(model, x.data(), f.data(), 1, out.data(), n, 2)) << n;
    x[6 * (n - 1) + 4] = 0.0;
    f[n / 2] = std::numeric_limits<double>::infinity();
    EXPECT_FALSE(Derivatives(model, x.data(), f.data(), 1, out.data(), n, 2)) << n;
  }
}

// The drive's transport delay: a plant with a delay of d periods fed u_k
// moves exactly as one without it fed u_k-d (0 V for k < d), bit for bit:
// the delay is the command sequence shifted and nothing else.
TEST(Plant, ADriveDelayIsTheCommandsOfDPeriodsBefore) {
  SimulatedPlantParams p = EffectivePlantParams(Preset("fig6"));
  p.noise_variance.setZero();
  const State x0 = (State() << 0.0, 0.05, -0.02, 0.0, 0.0, 0.0).finished();
  for (const int d : {1, 3, 20}) {
    SimulatedPlantParams delayed = p;
    delayed.command_delay_periods = d;
    SimulatedPlant a(delayed, x0), b(p, x0);
    std::vector<double> u;
    for (int k = 0; k < 200; ++k) u.push_back(std::sin(0.05 * k) * 3.0 + 0.5);
    for (int k = 0; k < 200; ++k) {
      a.Write(u[static_cast<std::size_t>(k)]);
      b.Write(k >= d ? u[static_cast<std::size_t>(k - d)] : 0.0);
      EXPECT_EQ(a.command_v(), b.command_v()) << "d " << d << ", period " << k;
      a.Advance(1e-3);
      b.Advance(1e-3);
    }
    EXPECT_EQ(a.state(), b.state()) << "d " << d;
  }
}

// White noise on the command: over 40000 periods its sample mean is within 4
// standard errors of 0 (sigma / sqrt(n) = 0.0025 V) and its sample standard
// deviation within 3% of sigma (the standard error of a sample deviation is
// sigma / sqrt(2 n), 0.35%: 3% is over 8 of them); the same seed gives the
// same noise, and the measurement noise draws what it drew without it.
TEST(Plant, CommandNoiseHasItsDeviationAndLeavesTheMeasurementNoiseAlone) {
  SimulationConfig c = Preset("fig7");
  c.command_noise_v = 0.5;
  const SimulatedPlantParams noisy = EffectivePlantParams(c);
  c.command_noise_v = 0.0;
  const SimulatedPlantParams quiet = EffectivePlantParams(c);
  SimulatedPlant a(noisy, c.x0), b(quiet, c.x0), a2(noisy, c.x0);
  const int n = 40000;
  double sum = 0.0, sum2 = 0.0;
  for (int k = 0; k < n; ++k) {
    const Measurement ma = a.Read(), mb = b.Read();
    ASSERT_EQ(ma.positions, mb.positions) << "period " << k;
    a.Write(1.0);  // the noise rides on the command
    a2.Write(1.0);
    ASSERT_EQ(a.command_v(), a2.command_v());
    const double e = a.command_v() - 1.0;
    sum += e;
    sum2 += e * e;
    a.Hold(1e-3);  // the clock moves, the rig stays (the measurements stay comparable)
    a2.Hold(1e-3);
    b.Hold(1e-3);
  }
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_LT(std::abs(mean), 4.0 * 0.5 / std::sqrt(n));
  EXPECT_NEAR(sd, 0.5, 0.03 * 0.5);
}

TEST(Simulator, ADriveDelayOfPartPeriodsOrOutOfRangeIsRefused) {
  SimulationConfig c = Preset("fig6");
  c.drive_delay_s = 0.0025;  // 2.5 periods
  try {
    ValidateSimulation(c);
    FAIL() << "no exception";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("whole number of sample periods"), std::string::npos)
        << e.what();
  }
  c.drive_delay_s = 0.2;
  EXPECT_THROW(ValidateSimulation(c), InputError);
  c.drive_delay_s = 0.003;
  EXPECT_NO_THROW(ValidateSimulation(c));
  EXPECT_EQ(DriveDelayPeriods(c), 3);
  c.command_noise_v = -1.0;
  EXPECT_THROW(ValidateSimulation(c), InputError);
}

// The drive's lag and the rig's dead time against their closed forms: 1 V
// written every period from t = 0 through a 2-period dead time and a 4 ms
// lag reaches the drive as v(t) = 1 - e^(-(t - 2 Ts) / lag) from t = 2 Ts
// (0 before); with no rail friction the only horizontal force on the whole
// rig is the drive's (gravity is vertical, the joints' torques internal), so
// the horizontal momentum p = (M(q) qd)_0 is its impulse, newton_per_volt
// (t' - lag (1 - e^(-t' / lag))), t' = t - 2 Ts. The drive's voltage is
// exact to rounding (1e-13: a product of 4 x 60 exponentials' factors); the
// momentum to RK4's global error, which the lag's force, held at its exact
// mean over each quarter-millisecond sub-step, adds to: 1e-9 N s is 1e-7 of
// the impulse, and the same run with the lag left out misses it by 4e-3.
TEST(Plant, TheDrivesLagAndDeadTimeAreTheirClosedForms) {
  SimulationConfig c = Preset("fig6");
  c.noise_variance.setZero();
  c.rig.cart.friction_n_s_per_m = 0.0;
  c.rig.actuator.newton_per_volt = 0.8;
  c.rig.actuator.lag_s = 0.004;
  c.rig.actuator.delay_s = 0.002;
  ValidateSimulation(c);
  const SimulatedPlantParams p = EffectivePlantParams(c);
  ASSERT_EQ(p.command_delay_periods, 2);
  EXPECT_FALSE(p.ConstantForceRk4());  // (the lag's force varies over a period)
  const State x0 = State::Zero();
  SimulatedPlant plant(p, x0);
  const EulerLagrangeModel el(c.rig);
  const double ts = 1e-3, lag = 0.004, d = 2 * ts;
  double worst_v = 0.0, worst_p = 0.0, without_lag = 0.0;
  for (int k = 0; k < 60; ++k) {
    plant.Write(1.0);
    plant.Advance(ts);
    const double t = (k + 1) * ts, tp = std::max(0.0, t - d);
    const double v = tp > 0.0 ? 1.0 - std::exp(-tp / lag) : 0.0;
    worst_v = std::max(worst_v, std::abs(plant.drive_v() - v));
    const State& x = plant.state();
    const double momentum = (el.MassMatrix(x.head<3>()) * x.tail<3>())[0];
    const double impulse = 0.8 * (tp - lag * -std::expm1(-tp / lag));
    worst_p = std::max(worst_p, std::abs(momentum - impulse));
    without_lag = std::max(without_lag, std::abs(momentum - 0.8 * tp));
  }
  EXPECT_LT(worst_v, 1e-13);
  EXPECT_LT(worst_p, 1e-9);
  EXPECT_GT(without_lag, 1e-3);  // (the check can tell a lag from none)
}

// The rig's dead time is the delay line a scenario's drive_delay is: the
// same run either way, bit for bit, and the two add up.
TEST(Plant, TheRigsDeadTimeIsTheScenariosDriveDelay) {
  SimulationConfig a = Preset("fig6"), b = Preset("fig6");
  a.rig.actuator.delay_s = 0.003;
  b.drive_delay_s = 0.003;
  EXPECT_EQ(EffectivePlantParams(a).command_delay_periods, 3);
  EXPECT_EQ(Simulate(a).final_state, Simulate(b).final_state);
  b.rig.actuator.delay_s = 0.002;
  EXPECT_EQ(DriveDelayPeriods(b), 5);
  a.rig.actuator.delay_s = 0.0025;
  try {
    ValidateSimulation(a);
    FAIL() << "no exception";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("actuator.delay_s = 0.0025 s: expected a whole number"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace cpdip
