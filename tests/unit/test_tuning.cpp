// Tuning a running loop (loop/tuning.hpp): the sampled loop's analysis
// against a second formulation (the LQG analysis) and against the library's
// own controller run on the same linear plant (the margin is where it stops
// holding the rig), every refusal of the check, the hand-over's whole sets
// across threads, the ramp, the bumpless transfer and the undo, and a
// simulation's scheduled change.

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <limits>
#include <thread>

#include "cpdip/control/controller.hpp"
#include "cpdip/control/design.hpp"
#include "cpdip/control/kalman.hpp"
#include "cpdip/control/loop_analysis.hpp"
#include "cpdip/control/lqr.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/loop/tuning.hpp"
#include "cpdip/paper/paper.hpp"
#include "cpdip/paper/presets.hpp"
#include "cpdip/sim/simulator.hpp"

namespace cpdip {
namespace {

constexpr double kTs = 1e-3;

// the run's model of fig6 (eq 31, eq 32's filters), or with the Kalman filter
TuningModel ModelOf(const SimulationConfig& c, double lag_s = 0.0, int delay = 0) {
  const ControllerParams p = EffectiveControllerParams(c);
  return TuningModel(c.rig, p, EffectiveSupervisorLimits(c), EffectiveRailLimit(c), lag_s, delay,
                     c.tuning);
}

SimulationConfig Fig6(EstimatorKind estimator = EstimatorKind::kFilters) {
  SimulationConfig c = Preset("fig6");
  c.controller.estimator = estimator;
  return c;
}

ParameterAssignment Assign(const std::string& name, std::vector<double> numbers,
                           bool boolean = false) {
  return ParameterAssignment{name, std::move(numbers), boolean};
}

std::vector<double> Numbers(const Gain& K) { return {K[0], K[1], K[2], K[3], K[4], K[5]}; }

// The loop's analysis of the Kalman filter is the LQG analysis of
// control/kalman.hpp, built on another state (the prediction x_k|k-1 where
// this one keeps the last estimate and command): the same margins and poles.
TEST(LoopAnalysis, TheKalmanLoopIsTheLqgAnalysisOnAnotherState) {
  const Rig rig = DefaultRig();
  const SampledModel m = SampledUprightModel(rig, kTs);
  const KalmanDesign f = DiscreteKalman(
      m.Ad, m.Bd, m.C, DefaultProcessNoise(kTs).asDiagonal(),
      DefaultMeasurementNoise(rig, Eigen::Vector3d::Zero()).asDiagonal().toDenseMatrix(), kTs);
  const EstimatorModel e =
      DesignEstimatorModel(rig, kTs, EstimatorKind::kKalman, std::nullopt,
                           DefaultMeasurementNoise(rig, Eigen::Vector3d::Zero()));
  const Gain K = EffectiveControllerParams(Fig6()).K;
  const LqgAnalysis lqg = AnalyseLqg(f, K);
  const DesignModel d = WithDrive(MakeDesignModel(rig, "el"), rig.actuator, rig.actuator.model);
  const SampledLoopAnalysis a =
      AnalyseSampledLoop(SampledPlantWithDrive(d.A, d.B, 0.0, 0, kTs), KalmanAsLinear(e), K, kTs);
  // (two state spaces of one loop: the phase margin from the same frequency
  // response by different eigen-solves and grids' refinements, 1e-5 deg; the
  // gain margins here by the radius, checked against the controller below)
  ASSERT_TRUE(lqg.margins.phase_deg && a.margins.phase_deg);
  EXPECT_NEAR(*a.margins.phase_deg, *lqg.margins.phase_deg, 1e-5);
  double lqg_radius = 0.0;
  for (const Pole& p : lqg.closed_loop_poles) lqg_radius = std::max(lqg_radius, std::abs(p.value));
  EXPECT_NEAR(a.spectral_radius, lqg_radius, 1e-9);  // (eigenvalues of a 12-state and a 13-state
                                                     // matrix of one loop: 1e-9 absolute)
}

// |x| over the last second of `seconds` against the first: the library's own
// controller (its estimator and law, not the analysis' matrices), its
// command scaled by `gain` at the plant's input (what a gain margin is
// about: a model-based estimator still predicts with the command it gave),
// on the linear sampled plant with the drive's lag and dead time.
double GrowthOver(const ControllerParams& base, double gain, const SampledDrivePlant& plant,
                  double seconds) {
  ControllerParams p = base;
  p.max_voltage_v = std::numeric_limits<double>::infinity();
  Controller c(p);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(plant.A.rows());
  x[1] = 1e-3;
  const int n = static_cast<int>(std::lround(seconds / kTs));
  double first = 0.0, last = 0.0;
  for (int k = 0; k < n; ++k) {
    Measurement m;
    m.t_s = k * kTs;
    m.positions = x.head<3>();
    if (k == 0) c.Reset(m);
    const double u = c.Step(m).u_v;
    c.Applied(u);
    const double size = x.head<6>().cwiseAbs().maxCoeff();
    if (k < 1000) first = std::max(first, size);
    if (k >= n - 1000) last = std::max(last, size);
    x = plant.A * x + plant.B * (gain * u);
  }
  return last / first;
}

// The analysis' gain margins are where the controller itself, run on the
// same plant, stops holding it: 3% inside the margin the rig settles, 3%
// outside it the deviation grows (30 s: at the margin the slowest pole's
// |z| moves by about 1e-4 per percent, so 3% decides within e^-1 at least).
TEST(LoopAnalysis, TheMarginIsWhereTheLibrarysControllerLosesTheLinearRig) {
  for (const EstimatorKind kind : {EstimatorKind::kFilters, EstimatorKind::kKalman}) {
    SCOPED_TRACE(std::string(ToString(kind)));
    const SimulationConfig cfg = Fig6(kind);
    const ControllerParams p = EffectiveControllerParams(cfg);
    const TuningModel model = ModelOf(cfg, 0.0005, 1);
    const SampledLoopAnalysis a = model.Analyse(model.initial());
    ASSERT_LT(a.spectral_radius, 1.0);
    const Rig& rig = cfg.rig;
    const DesignModel d = WithDrive(MakeDesignModel(rig, "el"), rig.actuator, rig.actuator.model);
    const SampledDrivePlant plant = SampledPlantWithDrive(d.A, d.B, 0.0005, 1, kTs);
    ASSERT_TRUE(a.margins.gain_lower.has_value());
    const double low = *a.margins.gain_lower;
    EXPECT_LT(GrowthOver(p, low * 1.03, plant, 30.0), 0.5) << "just above the lower margin";
    EXPECT_GT(GrowthOver(p, low * 0.97, plant, 30.0), 2.0) << "just below it";
    if (a.margins.gain_upper && *a.margins.gain_upper < 50.0) {
      const double high = *a.margins.gain_upper;
      EXPECT_LT(GrowthOver(p, high * 0.97, plant, 30.0), 0.5) << "below the upper margin";
      EXPECT_GT(GrowthOver(p, high * 1.03, plant, 30.0), 2.0) << "above it";
    }
  }
}

TEST(TuningModel, ThePapersOwnLoopPassesTheDefaultFloors) {
  const TuningModel model = ModelOf(Fig6());
  const TuningOutcome o = model.Check(
      model.initial(), std::vector{Assign("/cpdip/controller/K", Numbers(model.initial().K))});
  EXPECT_TRUE(o.accepted) << o.message;
  ASSERT_TRUE(o.loop.has_value());
  // eq 31 with eq 32's filters on the built-in rig (docs/tuning.md's figures)
  EXPECT_LT(o.loop->spectral_radius, 1.0);
  EXPECT_GE(*o.loop->margins.phase_deg, TuningSettings{}.min_phase_margin_deg);
}

TEST(TuningModel, EachBadChangeIsRefusedWithItsReasonAndNothingIsApplied) {
  const TuningModel model = ModelOf(Fig6());
  const TunedSet& now = model.initial();
  const auto check = [&](std::vector<ParameterAssignment> set, TuningReason reason,
                         const std::string& says) {
    const TuningOutcome o = model.Check(now, set);
    EXPECT_FALSE(o.accepted) << says;
    EXPECT_EQ(o.reason, reason) << o.message;
    EXPECT_NE(o.message.find(says), std::string::npos) << o.message;
    EXPECT_EQ(o.set.K, now.K);  // (the set refused keeps the gain in force)
    return o;
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> k = Numbers(now.K);
  k[2] = nan;
  check({Assign("/cpdip/controller/K", k)}, TuningReason::kNonFinite, "not finite");
  // no feedback: the upright rig is open-loop unstable
  const TuningOutcome zero = check({Assign("/cpdip/controller/K", std::vector<double>(6, 0.0))},
                                   TuningReason::kUnstable, "unstable");
  EXPECT_GE(zero.value, 1.0);
  // stable, but the gain can drop by less than the floor asks: eq 31 scaled
  // down to 0.6 of itself leaves 0.461 / 0.6 = 0.77 of a lower margin
  const TuningOutcome weak = check({Assign("/cpdip/controller/K", Numbers(now.K * 0.6))},
                                   TuningReason::kGainMargin, "lower gain margin");
  EXPECT_LT(weak.loop->spectral_radius, 1.0);
  EXPECT_GT(weak.value, 1.0 / model.settings().min_gain_margin);
  // a reference beyond 80% of the rail (the built-in rig's: 0.5 m)
  check({Assign("/cpdip/controller/x_ref", {0.45, 0, 0, 0, 0, 0})}, TuningReason::kOffRail,
        "beyond 80%");
  check({Assign("/cpdip/controller/x_ref", {0.1, 0, 0, 0.1, 0, 0})}, TuningReason::kNotStationary,
        "rates must be 0");
  // a supervisor's limit only tightens
  const double window = now.limits.angle_window_rad;
  ASSERT_TRUE(std::isfinite(window));
  check({Assign("/cpdip/limits/angle_window_rad", {2 * window})}, TuningReason::kLoosened,
        "loosen");
  check({Assign("/cpdip/limits/angle_window_rad", {0.0})}, TuningReason::kLoosened, "none");
  check({Assign("/cpdip/controller/gain", {1})}, TuningReason::kUnknownName, "no such parameter");
  check({Assign("/cpdip/controller/K", {1, 2, 3, 4, 5})}, TuningReason::kMalformed,
        "expected 6 numbers");
  check({Assign("/cpdip/test_signal/enabled", {1})}, TuningReason::kMalformed, "true or false");
  check({Assign("/cpdip/test_signal/amplitude_v", {11})}, TuningReason::kOutOfRange, "limit");
  check({Assign("/cpdip/estimator/measurement_noise", {1e-6, 1e-6, 1e-6})},
        TuningReason::kNotTunable, "not kalman");
  // one set, all or nothing: a good reference with a bad gain
  const TuningOutcome both = check({Assign("/cpdip/controller/x_ref", {0.1, 0, 0, 0, 0, 0}),
                                    Assign("/cpdip/controller/K", std::vector<double>(6, 0.0))},
                                   TuningReason::kUnstable, "unstable");
  EXPECT_EQ(both.set.x_ref, now.x_ref);
  EXPECT_EQ(both.parameter, FindTunableParameter("/cpdip/controller/K"));
}

TEST(TuningModel, AGoodChangeIsAcceptedWhole) {
  const TuningModel model = ModelOf(Fig6());
  const TunedSet& now = model.initial();
  const TuningOutcome o = model.Check(
      now,
      std::vector{Assign("/cpdip/controller/x_ref", {0.1, 0, 0, 0, 0, 0}),
                  Assign("/cpdip/limits/angle_window_rad", {0.5 * now.limits.angle_window_rad}),
                  Assign("/cpdip/test_signal/enabled", {1}, true)});
  ASSERT_TRUE(o.accepted) << o.message;
  EXPECT_EQ(o.set.x_ref[0], 0.1);
  EXPECT_EQ(o.set.limits.angle_window_rad, 0.5 * now.limits.angle_window_rad);
  EXPECT_TRUE(o.set.test_signal_enabled);
  EXPECT_EQ(o.set.test_amplitude_v, paper::kFig8ImpulseV);  // (fig6 has none: Fig 8's)
  EXPECT_EQ(o.set.K, now.K);
  EXPECT_EQ(o.set.changed, (1u << 1) | (1u << 8) | (1u << 4));
}

// Q and R give the discrete LQR gain at the run's period in the paper's
// convention (eq 31's: the Euler-Lagrange model, 1 V = 1 N), the one
// control/lqr.hpp's SampledLqr gives from the continuous model (another
// path to the same Riccati equation). The paper's own weights (eq 29, 30)
// so designed keep 4.4 deg of phase behind eq 32's filters on the built-in
// rig (eq 31's gain, which they do not give here, keeps 11.6): refused by
// the 10 deg floor; a lighter weight on th2 keeps 14.4 deg.
TEST(TuningModel, WeightsDesignTheSampledLqrGainOfTheRunsRig) {
  const TuningModel model = ModelOf(Fig6());
  const std::vector<double> paper_q(paper::kQDiagonal.begin(), paper::kQDiagonal.end());
  const TuningOutcome paper_weights =
      model.Check(model.initial(), std::vector{Assign("/cpdip/controller/Q", paper_q),
                                               Assign("/cpdip/controller/R", {paper::kR})});
  EXPECT_FALSE(paper_weights.accepted);
  EXPECT_EQ(paper_weights.reason, TuningReason::kPhaseMargin) << paper_weights.message;
  const std::vector<double> q = {10, 100, 100, 0, 0.1, 0.1};
  const TuningOutcome o = model.Check(
      model.initial(),
      std::vector{Assign("/cpdip/controller/Q", q), Assign("/cpdip/controller/R", {paper::kR})});
  ASSERT_TRUE(o.accepted) << o.message;
  const DesignModel d = MakeDesignModel(DefaultRig(), "el");
  Eigen::MatrixXd Q = Eigen::MatrixXd::Zero(6, 6);
  for (int i = 0; i < 6; ++i) Q(i, i) = q[static_cast<std::size_t>(i)];
  const LqrResult lqr = SampledLqr(d.A, d.B, Q, paper::R(), kTs);
  // (one DARE by two routes: 1e-8 relative)
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(o.set.K[i], lqr.K(0, i), 1e-8 * std::abs(lqr.K(0, i)));
  // only one of them: the run's gain was given, not designed
  const TuningOutcome alone =
      model.Check(model.initial(), std::vector{Assign("/cpdip/controller/R", {1})});
  EXPECT_FALSE(alone.accepted);
  EXPECT_EQ(alone.reason, TuningReason::kMalformed);
}

TEST(TuningModel, TheKalmanFiltersNoiseIsRedesignedAndChecked) {
  const TuningModel model = ModelOf(Fig6(EstimatorKind::kKalman));
  const TunedSet& now = model.initial();
  ASSERT_TRUE(now.has_kalman);
  // four times the variances in force
  const Eigen::Vector3d v = 4.0 * now.measurement_noise;
  const TuningOutcome o = model.Check(
      now, std::vector{Assign("/cpdip/estimator/measurement_noise", {v[0], v[1], v[2]})});
  ASSERT_TRUE(o.accepted) << o.message;
  // the filter of those noises, designed as the scenario's would be
  const EstimatorModel e = DesignEstimatorModel(DefaultRig(), kTs, EstimatorKind::kKalman,
                                                Eigen::Matrix<double, 6, 1>(now.process_noise), v);
  const KalmanConstants k = KalmanConstants::Of(e, now.K, now.x_ref);
  for (int i = 0; i < 18; ++i) EXPECT_EQ(o.set.kalman.l[i], k.l[i]);
}

TEST(TuningModel, ParseAssignmentReadsNumbersBooleansAndLists) {
  const ParameterAssignment a = ParseAssignment("controller/x_ref=[0.1, 0,0,0,0,0]");
  EXPECT_EQ(a.name, "/cpdip/controller/x_ref");
  EXPECT_EQ(a.numbers.size(), 6u);
  EXPECT_EQ(a.numbers[0], 0.1);
  const ParameterAssignment b = ParseAssignment("/cpdip/test_signal/enabled=true");
  EXPECT_TRUE(b.boolean);
  EXPECT_EQ(b.numbers, std::vector<double>{1.0});
  EXPECT_THROW(ParseAssignment("controller/K"), InputError);
  EXPECT_THROW(ParseAssignment("controller/K=1,two"), InputError);
  EXPECT_THROW(ParseAssignment("controller/K=1,,2"), InputError);
}

// The producer publishes sets whose six gains are all i; the consumer must
// never see a set mixing two (a torn copy), and the i it sees only grow.
TEST(TuningInbox, ASetIsTakenWholeAcrossThreads) {
  TuningInbox inbox;
  constexpr int kSets = 20000;
  std::atomic<bool> done{false};
  std::thread producer([&] {
    TunedSet s;
    for (int i = 1; i <= kSets; ++i) {
      s.K.setConstant(i);
      s.request = static_cast<std::uint32_t>(i);
      inbox.Publish(s);
    }
    done = true;
  });
  std::uint32_t last = 0;
  long torn = 0, backwards = 0, taken = 0;
  for (;;) {
    const bool finished = done.load();
    while (const TunedSet* s = inbox.Take()) {
      ++taken;
      torn += (s->K.array() != s->K[0]).any() || s->K[0] != s->request ? 1 : 0;
      backwards += s->request <= last ? 1 : 0;
      last = s->request;
    }
    if (finished) break;
  }
  producer.join();
  EXPECT_EQ(torn, 0);
  EXPECT_EQ(backwards, 0);
  EXPECT_EQ(last, static_cast<std::uint32_t>(kSets));  // the newest is always taken last
  EXPECT_GT(taken, 0);
}

// The ideal loop's controller (the law on the exact state, no limit): with
// K = [1, 0, ...] and x = 0 its command is -(0 - x_ref) = x_ref[0], so the
// commands trace the ramp itself.
TEST(LoopTuning, AReferenceMovesAlongARampOfTheStatedSpeed) {
  ControllerParams p = ControllerParams::FromRig(DefaultRig());
  p.full_state = true;
  p.K << 1, 0, 0, 0, 0, 0;
  Controller c(p);
  Supervisor sup(SupervisorLimits{});
  TunedSet start;
  start.K = p.K;
  TuningSettings settings;  // 0.1 m/s
  LoopTuning t(start, settings, kTs);
  TunedSet next = start;
  next.x_ref[0] = 0.05;  // 0.5 s at 0.1 m/s: 500 periods
  Measurement m;
  m.has_full_state = true;
  m.full_state.setZero();
  std::vector<double> u;
  for (int k = 0; k < 700; ++k) {
    if (k == 100) t.Apply(next, k, c, sup);
    t.BeginPeriod(k, c);
    u.push_back(c.Step(m).u_v);
  }
  EXPECT_EQ(u[99], 0.0);
  for (int j = 0; j < 500; ++j) {
    // (x_ref = 0.05 (j + 1) / 500: one rounding of the product)
    EXPECT_NEAR(u[static_cast<std::size_t>(100 + j)], 0.05 * (j + 1) / 500.0, 1e-17) << j;
  }
  EXPECT_EQ(u[599], 0.05);  // the end exactly, and held
  EXPECT_EQ(u[699], 0.05);
  EXPECT_FALSE(t.ramping());
}

// A gain changed with the cart 5 cm off: the new law's command is 1.58 V
// away from the old one's. The command does not jump: the first period
// after the change gives the old law's command, and the offset fades at the
// transfer's 200 V/s (0.2 V a period) until the command is the new law's.
TEST(LoopTuning, AGainChangeIsBumpless) {
  ControllerParams p = ControllerParams::FromRig(DefaultRig());
  p.K << 31.6228, -152.2980, -363.5368, 28.6113, -40.1372, -25.3043;  // eq 31
  Controller c(p), reference(p);
  Supervisor sup(SupervisorLimits{});
  TunedSet start;
  start.K = p.K;
  LoopTuning t(start, TuningSettings{}, kTs);
  TunedSet next = start;
  next.K[0] = 2 * p.K[0];  // +31.6 V/m on 5 cm: the law moves by 1.58 V
  ControllerParams q = p;
  q.K = next.K;
  Controller after(q);
  Measurement m;
  m.positions << 0.05, 0, 0;
  double last = 0.0;
  int limited = 0;
  for (int k = 0; k < 200; ++k) {
    m.t_s = k * kTs;
    if (k == 0) {
      c.Reset(m);
      after.Reset(m);
    }
    if (k == 100) t.Apply(next, k, c, sup);
    t.BeginPeriod(k, c);
    const double u = c.Step(m).u_v;
    const double want = after.Step(m).u_v;  // the new law from the start (settled filters)
    if (k >= 100) {
      EXPECT_LE(std::abs(u - last), 0.2 + 1e-12) << k;
      if (u != want) ++limited;
    }
    if (k == 199) {
      EXPECT_EQ(u, want);
      EXPECT_FALSE(c.transferring());
    }
    last = u;
  }
  EXPECT_EQ(limited, 8);  // 1.58 V faded in 0.2 V steps: 8 periods offset, the 9th the law's
}

TEST(LoopTuning, ATripSoonAfterAChangeBlamesItAndTheNextArmRunsTheLastGoodSet) {
  ControllerParams p = ControllerParams::FromRig(DefaultRig());
  Controller c(p);
  Supervisor sup(SupervisorLimits{});
  TunedSet start;
  start.request = 0;
  LoopTuning t(start, TuningSettings{}, kTs);  // 2 s: 2000 periods
  TunedSet bad = start;
  bad.request = 7;
  bad.limits.angle_window_rad = 1e-4;
  t.Apply(bad, 100, c, sup);
  for (int k = 100; k < 150; ++k) t.BeginPeriod(k, c);
  EXPECT_EQ(t.Tripped(150), 7u);
  EXPECT_EQ(t.good().request, 0u);
  t.Rearm(200, c, sup);
  EXPECT_EQ(t.in_force().request, 0u);
  EXPECT_EQ(sup.limits().angle_window_rad, start.limits.angle_window_rad);
  // a change that ran its 2 s without a trip is good; a later trip blames nothing
  TunedSet fine = start;
  fine.request = 8;
  fine.x_ref[0] = 0.01;
  t.Apply(fine, 300, c, sup);
  for (int k = 300; k <= 2300; ++k) t.BeginPeriod(k, c);
  EXPECT_EQ(t.good().request, 8u);
  EXPECT_EQ(t.Tripped(2400), 0u);
}

// Retuning to the values in force changes nothing, bit for bit (the
// filters' and the Kalman filter's loops: the law refolded into the
// filter's update gives the same constants).
TEST(Simulate, RetuningToTheSameValuesChangesNothing) {
  for (const EstimatorKind kind : {EstimatorKind::kFilters, EstimatorKind::kKalman}) {
    SimulationConfig c = Fig6(kind);
    c.duration_s = 3.0;
    const SimulationResult plain = Simulate(c);
    c.tuning_changes.push_back(
        {1000, {Assign("/cpdip/controller/K", Numbers(EffectiveControllerParams(c).K))}});
    const SimulationResult tuned = Simulate(c);
    ASSERT_EQ(plain.trajectory.size(), tuned.trajectory.size());
    std::size_t differ = 0;
    for (std::size_t i = 0; i < plain.trajectory.size(); ++i) {
      differ += plain.trajectory[i].u != tuned.trajectory[i].u ? 1 : 0;
    }
    EXPECT_EQ(differ, 0u) << ToString(kind);
  }
}

// A new reference moves the cart there. The ideal loop (the exact state,
// the law alone) holds x = x_ref exactly once settled: 12 s after a 10 cm
// step at 2 s its slowest pole (|z| = 0.99896 a period, 1 s) has left
// 0.1 e^-12 = 6e-7 m. The paper's loop (eq 32's filters on the encoders)
// hunts by a few mm about its rest (fig6 rests 7.5 mm off centre before
// any change): its mean moves by the step within that hunting's 3 mm.
TEST(Simulate, AScheduledReferenceMovesTheCartByThatDistance) {
  SimulationConfig c = Fig6();
  c.duration_s = 14.0;
  c.ideal = true;
  c.tuning_changes.push_back({2000, {Assign("/cpdip/controller/x_ref", {0.1, 0, 0, 0, 0, 0})}});
  const SimulationResult ideal = Simulate(c);
  ASSERT_FALSE(ideal.fell) << ideal.fell_reason;
  EXPECT_NEAR(ideal.final_state[0], 0.1, 1e-5);
  c.ideal = false;
  const SimulationResult paper = Simulate(c);
  ASSERT_FALSE(paper.fell) << paper.fell_reason;
  const auto mean = [&](int from, int to) {
    double sum = 0.0;
    for (int k = from; k < to; ++k) sum += paper.trajectory[static_cast<std::size_t>(k)].x[0];
    return sum / (to - from);
  };
  EXPECT_NEAR(mean(10000, 14000) - mean(1000, 2000), 0.1, 3e-3);
  // a refused change is the simulation's error, naming the period
  c.tuning_changes[0].set[0].numbers[0] = 0.45;
  try {
    Simulate(c);
    ADD_FAILURE() << "an off-rail reference was taken";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("period 2000"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace cpdip
