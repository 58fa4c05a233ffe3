// The controller's estimators in the loop (issue 29): the Kalman filter's
// period against the filter's equations written out with the design's own
// matrices, its convergence in closed form on the sampled model, the command
// it predicts with, the skipped periods, the EKF on a free swing far from
// upright, every preset with each estimator, the scenario's [estimator]
// section and the program's --estimator.

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <unistd.h>
#include <Eigen/Dense>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "cli_run.hpp"
#include "cpdip/control/controller.hpp"
#include "cpdip/control/kalman.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/io/scenario_file.hpp"
#include "cpdip/paper/paper.hpp"
#include "cpdip/paper/presets.hpp"
#include "cpdip/plant/simulated_plant.hpp"
#include "cpdip/sim/simulator.hpp"
#include "test_support.hpp"

namespace cpdip {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

SimulationConfig WithEstimator(SimulationConfig c, EstimatorKind kind) {
  c.controller.estimator = kind;
  return c;
}

Measurement At(const Eigen::Vector3d& y) {
  Measurement m;
  m.positions = y;
  return m;
}

// The Kalman controller's estimate, period by period, equals the filter's
// equations evaluated with the design's dynamic matrices (Eigen's products,
// another summation order: equal to round-off, 1e-12 of the state's size)
// on random readings and random applied commands.
TEST(Estimator, KalmanPeriodIsTheFiltersEquations) {
  const SimulationConfig c = WithEstimator(Preset("fig7"), EstimatorKind::kKalman);
  const ControllerParams p = EffectiveControllerParams(c);
  const SampledModel m = SampledUprightModel(c.rig, p.period_s);
  const KalmanDesign d =
      DiscreteKalman(m.Ad, m.Bd, m.C, DefaultProcessNoise(p.period_s).asDiagonal(),
                     DefaultMeasurementNoise(c.rig, c.noise_variance).asDiagonal(), p.period_s);
  Controller controller(p);
  std::mt19937_64 gen(29);
  std::normal_distribution<double> n(0.0, 0.02);
  Eigen::Vector3d y(0.01, 0.02, -0.02);
  controller.Reset(At(y));
  VectorXd xh(6);
  xh << y, 0.0, 0.0, 0.0;  // the first period: at rest on the readings
  double u_applied = 0.0;
  int unsaturated = 0;
  for (int k = 0; k < 2000; ++k) {
    if (k > 0) {
      y += Eigen::Vector3d(n(gen), n(gen), n(gen)) * 0.1;
      const VectorXd xp = d.Ad * xh + d.Bd * u_applied;
      xh = xp + d.L * (y - d.C * xp);
    }
    const ControllerOutput out = controller.Step(At(y));
    ASSERT_LT((out.estimate - xh).norm(), 1e-12 * std::max(1.0, xh.norm())) << "period " << k;
    // the command is the law on that estimate (folded into the update: equal
    // to round-off of its terms, 1e-12 of sum |K_i x_i|)
    if (!out.saturated) {
      ++unsaturated;
      const double scale = (p.K.cwiseAbs() * xh.cwiseAbs()).value() + 1.0;
      ASSERT_NEAR(out.u_v, Controller::Law(p, State(xh)), 1e-12 * scale) << "period " << k;
    }
    // the plant got something else than the controller asked for (a supervisor
    // or a drive): the prediction must use what it got
    u_applied = k % 3 == 0 ? 0.0 : out.u_v + n(gen);
    controller.Applied(u_applied);
  }
  EXPECT_GT(unsaturated, 200) << "the command's check ran";
}

// On the exact sampled model without noise, the a-posteriori error obeys
// e_k|k = (I - L C) Ad e_k-1|k-1 (the applied command cancels): the loop's
// error equals that closed form, and it decays at the estimator's poles.
TEST(Estimator, KalmanErrorInTheLoopIsTheClosedForm) {
  const SimulationConfig c = WithEstimator(Preset("fig6"), EstimatorKind::kKalman);
  const ControllerParams p = EffectiveControllerParams(c);
  const EstimatorModel& e = *p.estimator_model;
  Controller controller(p);
  State x;
  x << 0.0, 0.02, -0.02, 0.05, -0.3, 0.4;  // moving: the first estimate (at rest) is wrong
  controller.Reset(At(x.head<3>()));
  State err = x;
  err.head<3>().setZero();  // e_0|0 = x - [y, 0]
  const Eigen::Matrix<double, 6, 6> F =
      (Eigen::Matrix<double, 6, 6>::Identity() - e.L * Eigen::Matrix<double, 3, 6>::Identity()) *
      e.Ad;
  const double e0 = err.norm();
  const Eigen::EigenSolver<MatrixXd> eig{MatrixXd(F)};
  const double rho = eig.eigenvalues().cwiseAbs().maxCoeff();
  for (int k = 0; k < 1500; ++k) {
    if (k > 0) err = F * err;
    const ControllerOutput out = controller.Step(At(x.head<3>()));
    // (round-off of the state, ~1e-16 of it per period, accumulates over the
    // periods: 1e-10 of e_0 holds it with room)
    ASSERT_LT(((x - out.estimate) - err).norm(), 1e-10 * e0) << "period " << k;
    controller.Applied(out.u_v);
    x = e.Ad * x + e.Bd * out.u_v;
  }
  // the slowest pole's rate (a factor 10 for the modes' mixing at the start)
  EXPECT_LT(err.norm(), 10.0 * std::pow(rho, 1499) * e0);
  EXPECT_LT(rho, 1.0);
}

// Skipped periods are predicted with the held command, no update.
TEST(Estimator, SkippedPeriodsArePredicted) {
  const SimulationConfig c = WithEstimator(Preset("fig7"), EstimatorKind::kKalman);
  const ControllerParams p = EffectiveControllerParams(c);
  const EstimatorModel& e = *p.estimator_model;
  Controller a(p);
  const Eigen::Vector3d y0(0.0, 0.02, -0.01), y1(0.001, 0.019, -0.009);
  a.Reset(At(y0));
  a.Step(At(y0));
  a.Applied(1.5);
  a.Skip(3);
  const ControllerOutput out = a.Step(At(y1));
  // by hand: three predictions, then the period's own
  Controller r(p);
  r.Reset(At(y0));
  State x = r.Step(At(y0)).estimate;
  EXPECT_EQ(x.tail<3>(), Eigen::Vector3d::Zero()) << "the first period: at rest";
  for (int k = 0; k < 3; ++k) x = e.Ad * x + e.Bd * 1.5;
  const State xp = e.Ad * x + e.Bd * 1.5;
  const State expected = xp + e.L * (y1 - xp.head<3>());
  EXPECT_LT((out.estimate - expected).norm(), 1e-12) << "(a state of size ~0.1: round-off)";
}

// The EKF follows a free swing far from upright, where the upright model
// is wrong: the true rates come from the simulated plant (4 RK4 steps a
// period) read by exact positions; the EKF predicts with one step of the same
// model, an error of order Ts^5 a period, so its rate error stays far below
// the linear filter's.
TEST(Estimator, ExtendedKalmanFollowsASwingTheLinearFilterCannot) {
  SimulationConfig c = Preset("fig6");
  c.controller.K.setZero();
  const State x0 = (State() << 0.0, 2.2, -0.5, 0.0, 0.0, 0.0).finished();  // 126 deg down
  double worst[2] = {0.0, 0.0};
  const EstimatorKind kinds[2] = {EstimatorKind::kExtendedKalman, EstimatorKind::kKalman};
  for (int which = 0; which < 2; ++which) {
    Controller controller(EffectiveControllerParams(WithEstimator(c, kinds[which])));
    SimulatedPlantParams pp = EffectivePlantParams(c);
    SimulatedPlant plant(pp, x0);
    controller.Reset(At(x0.head<3>()));
    for (int k = 0; k < 3000; ++k) {
      const State& x = plant.state();
      const ControllerOutput out = controller.Step(At(x.head<3>()));
      controller.Applied(0.0);  // free: the drive off
      if (k >= 1000) {          // after the first second (the start at rest on the readings)
        worst[which] = std::max(worst[which], (out.estimate - x).tail<3>().cwiseAbs().maxCoeff());
      }
      plant.Write(0.0);
      plant.Advance(c.controller.period_s);
    }
  }
  // the swing's rates reach several rad/s: the EKF within 1e-4 rad/s
  // (measured 1.3e-6), the linear filter off by more than 0.1 rad/s (measured 5)
  std::printf("rate error: EKF %.3g, linear %.3g rad/s\n", worst[0], worst[1]);
  EXPECT_LT(worst[0], 1e-4) << "EKF";
  EXPECT_GT(worst[1], 0.1) << "linear Kalman";
}

// Every preset that balances with eq 32's filters balances with the Kalman
// filter and with the EKF; the swing-up swings up and is caught with the EKF
// (the linear filter's model is upright's: docs/estimation.md); fig7-literal
// (erratum 11: its noise topples the filters' loop) balances with both.
TEST(Estimator, EveryPresetBalancesWithTheKalmanFilters) {
  for (const char* name : {"fig6", "fig7", "fig8", "fig7-literal"}) {
    for (EstimatorKind kind : {EstimatorKind::kKalman, EstimatorKind::kExtendedKalman}) {
      const SimulationResult r = Simulate(WithEstimator(Preset(name), kind));
      EXPECT_FALSE(r.fell) << name << " " << ToString(kind) << ": " << r.fell_reason;
      EXPECT_FALSE(r.tripped) << name << " " << ToString(kind) << ": " << r.trip_detail;
      EXPECT_LT(r.final_state.head<3>().cwiseAbs().maxCoeff(), 0.05) << name;
    }
  }
  const Scenario s = PresetScenario("swingup");
  for (EstimatorKind kind : {EstimatorKind::kExtendedKalman, EstimatorKind::kPlanKalman,
                             EstimatorKind::kFiltersThenKalman, EstimatorKind::kFilters}) {
    const SimulationResult r = Simulate(WithEstimator(s.config, kind));
    EXPECT_FALSE(r.fell) << ToString(kind) << ": " << r.fell_reason;
    EXPECT_FALSE(r.tripped) << ToString(kind) << ": " << r.trip_detail;
    EXPECT_LT(std::abs(r.final_state[1]) + std::abs(r.final_state[2]), 0.05)
        << ToString(kind) << ": caught upright";
  }
}

// Without a schedule the Kalman filter along the plan is the upright
// model's time-varying filter from P0, the steady-state filter's a-posteriori
// covariance (the DARE's): the recursion starts at its fixed point, so its
// estimates are the steady-state filter's (SteadyKalman, the DARE's L) to
// round-off, period by period, on random readings and applied commands.
TEST(Estimator, WithoutAScheduleTheFilterAlongThePlanIsTheSteadyStateFilter) {
  const SimulationConfig c = Preset("fig7");
  Controller a(EffectiveControllerParams(WithEstimator(c, EstimatorKind::kPlanKalman)));
  Controller b(EffectiveControllerParams(WithEstimator(c, EstimatorKind::kKalman)));
  std::mt19937_64 gen(38);
  std::normal_distribution<double> n(0.0, 0.002);
  Eigen::Vector3d y(0.01, 0.02, -0.02);
  a.Reset(At(y));
  b.Reset(At(y));
  double worst = 0.0;
  for (int k = 0; k < 3000; ++k) {
    y += Eigen::Vector3d(n(gen), n(gen), n(gen));
    const State ea = a.Step(At(y)).estimate, eb = b.Step(At(y)).estimate;
    worst = std::max(worst, (ea - eb).cwiseAbs().maxCoeff());
    const double u = 100.0 * n(gen);
    a.Applied(u);
    b.Applied(u);
  }
  // the covariance's recursion holds its fixed point to the DARE's residual
  // and round-off (~1e-13 relative): states of order 0.1, 1e-10 with room
  EXPECT_LT(worst, 1e-10);
}

// "filters-kalman", the swing-up's default: through the swing and in the
// first period caught the estimate is eq 32's filters on the tracking error,
// bit for bit (the "filters" loop's estimate on the same readings); from the
// next period on it is the steady-state Kalman filter's equations written
// out with the design's matrices (DiscreteKalman's Ad, Bd, L), started from
// that estimate: to round-off, 1e-12 of the state's size.
TEST(Estimator, FiltersThenKalmanIsTheFiltersThroughTheSwingAndTheKalmanFilterAfter) {
  const SimulationConfig c = PresetScenario("swingup").config;
  ASSERT_EQ(c.controller.estimator, EstimatorKind::kFiltersThenKalman) << "the preset's default";
  const ControllerParams p = EffectiveControllerParams(c);
  Controller a(p);
  Controller b(EffectiveControllerParams(WithEstimator(c, EstimatorKind::kFilters)));
  const TrackingSchedule& s = *p.tracking;
  const int n = s.samples();
  const SampledModel m = SampledUprightModel(c.rig, p.period_s);
  const KalmanDesign d =
      DiscreteKalman(m.Ad, m.Bd, m.C, DefaultProcessNoise(p.period_s).asDiagonal(),
                     DefaultMeasurementNoise(c.rig, c.noise_variance).asDiagonal(), p.period_s);
  testing::PlanReadings reading(s, 1e-3, 38);  // 1 mm, 1 mrad
  Eigen::Vector3d y = reading(0);
  a.Reset(At(y));
  b.Reset(At(y));
  VectorXd xh(6);
  double u_applied = 0.0;
  for (int k = 0; k < n + 1000; ++k) {
    if (k > 0) y = reading(k);
    const ControllerOutput out = a.Step(At(y));
    if (k <= n) {
      const State filters = b.Step(At(y)).estimate;
      ASSERT_EQ(out.estimate, filters) << "period " << k;
      xh = filters;
    } else {
      const VectorXd xp = d.Ad * xh + d.Bd * u_applied;
      xh = xp + d.L * (y - d.C * xp);
      ASSERT_LT((out.estimate - xh).norm(), 1e-12 * std::max(1.0, xh.norm())) << "period " << k;
    }
    u_applied = out.u_v + 100.0 * reading.Normal();
    a.Applied(u_applied);
    b.Applied(u_applied);
  }
  EXPECT_TRUE(a.caught());
}

// Why the swing-up's default is "filters-kalman" (docs/swingup.md): on Fig
// 7's noise (seeded: the same run every time) the balance after the catch
// needs much less command than with eq 32's filters throughout, which
// chatter to the limit (measured 1.32 V RMS against 4.29 V over the 4.5 s
// after the first half second of balance; asserted at half, room for a
// change of seed or W), and both swing up and are caught.
TEST(Estimator, TheSwingUpsDefaultQuietsTheBalanceAfterTheCatch) {
  SimulationConfig c = PresetScenario("swingup").config;
  c.record = true;
  const double catch_s = c.controller.tracking->samples() * c.controller.period_s;
  const auto rms_after = [&](const SimulationResult& r) {
    double sum = 0.0;
    int count = 0;
    for (const auto& sample : r.trajectory) {
      if (sample.t < catch_s + 0.5) continue;
      sum += sample.u * sample.u;
      ++count;
    }
    EXPECT_GT(count, 4000) << "the balance after the catch was recorded";
    return std::sqrt(sum / std::max(count, 1));
  };
  const SimulationResult def = Simulate(c);
  const SimulationResult filters = Simulate(WithEstimator(c, EstimatorKind::kFilters));
  ASSERT_FALSE(def.fell) << def.fell_reason;
  ASSERT_FALSE(filters.fell) << filters.fell_reason;
  const double q = rms_after(def), f = rms_after(filters);
  std::printf("RMS command after the catch: filters-kalman %.3f V, filters %.3f V\n", q, f);
  EXPECT_LT(q, 0.5 * f);
}

// Fig 7's noise (seeded, so the same run every time): the Kalman filter's
// command is much quieter than the filters' (measured 1.35 V RMS against
// 4.17 V; asserted at half, room for a change of the noise's seed or the
// default W).
TEST(Estimator, KalmanQuietsTheCommandOnFig7sNoise) {
  const SimulationResult f = Simulate(Preset("fig7"));
  const SimulationResult k = Simulate(WithEstimator(Preset("fig7"), EstimatorKind::kKalman));
  ASSERT_FALSE(f.fell);
  ASSERT_FALSE(k.fell);
  EXPECT_LT(k.summary.u_rms, 0.5 * f.summary.u_rms);
}

// A batch (the lockstep lanes) gives each run what Simulate gives it alone.
TEST(Estimator, BatchEqualsSimulate) {
  std::vector<SimulationConfig> configs;
  for (int i = 0; i < 5; ++i) {
    SimulationConfig c = WithEstimator(
        Preset("fig7"), i % 2 ? EstimatorKind::kKalman : EstimatorKind::kExtendedKalman);
    c.duration_s = 2.0;
    c.x0[1] = 0.01 * i;
    c.seed = 10 + i;
    configs.push_back(c);
  }
  const std::vector<SimulationResult> batch = SimulateBatch(configs, 2);
  for (std::size_t i = 0; i < configs.size(); ++i) {
    const SimulationResult one = Simulate(configs[i]);
    ASSERT_EQ(batch[i].trajectory.size(), one.trajectory.size());
    for (std::size_t k = 0; k < one.trajectory.size(); ++k) {
      ASSERT_EQ(batch[i].trajectory[k].u, one.trajectory[k].u) << i << " " << k;
      ASSERT_EQ(batch[i].trajectory[k].estimated, one.trajectory[k].estimated) << i << " " << k;
    }
  }
}

// A batch designs each distinct Kalman filter once (one DARE for a grid of
// initial states, not two per run) and gives every run the filter of its own
// rig, period and noise: runs that differ only in x0, in the rig's mass, in
// the measurement noise or in the period each equal Simulate of their own
// configuration bit for bit, which a filter shared across any of these
// differences would break (the estimates would differ at the first period)
TEST(Estimator, ABatchSharesAFilterOnlyAmongRunsItFits) {
  SimulationConfig base = WithEstimator(Preset("fig7"), EstimatorKind::kKalman);
  base.duration_s = 0.5;
  std::vector<SimulationConfig> configs(6, base);
  configs[1].x0[1] = 0.03;                // the same filter as run 0
  configs[2].rig.cart.mass_kg *= 1.2;     // another rig
  configs[3].noise_variance[1] *= 4.0;    // another V
  configs[4].controller.period_s = 2e-3;  // another period
  configs[5].controller.process_noise = Eigen::Matrix<double, 6, 1>::Constant(1e-6);  // another W
  const std::vector<SimulationResult> batch = SimulateBatch(configs, 2);
  for (std::size_t i = 0; i < configs.size(); ++i) {
    const SimulationResult one = Simulate(configs[i]);
    ASSERT_EQ(batch[i].trajectory.size(), one.trajectory.size()) << i;
    for (std::size_t k = 0; k < one.trajectory.size(); ++k) {
      ASSERT_EQ(batch[i].trajectory[k].estimated, one.trajectory[k].estimated) << i << " " << k;
      ASSERT_EQ(batch[i].trajectory[k].u, one.trajectory[k].u) << i << " " << k;
    }
  }
  // and the filters differ where the runs do: each change moves the estimate
  for (std::size_t i = 2; i < configs.size(); ++i) {
    EXPECT_NE(batch[i].trajectory[5].estimated, batch[0].trajectory[5].estimated) << i;
  }
  // a bad period is refused as such, before any design
  SimulationConfig bad = base;
  bad.controller.period_s = -1.0;
  try {
    SimulateBatch({bad, base}, 1);
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("run 1: sample period -1 s"), std::string::npos)
        << e.what();
  }
}

TEST(Estimator, ScenarioSectionReadsWritesAndRefuses) {
  const std::string text =
      "preset = \"fig7\"\n[estimator]\nkind = \"kalman\"\n"
      "process_noise = [1e-12, 1e-10, 1e-10, 1e-6, 1e-4, 1e-4]\n"
      "measurement_noise = [1e-6, 1e-5, 1e-5]\n";
  const Scenario s = ParseScenario(text, "est.toml", ".");
  EXPECT_EQ(s.config.controller.estimator, EstimatorKind::kKalman);
  ASSERT_TRUE(s.config.controller.process_noise);
  EXPECT_EQ((*s.config.controller.process_noise)[4], 1e-4);
  ASSERT_TRUE(s.config.controller.measurement_noise);
  EXPECT_EQ((*s.config.controller.measurement_noise)[0], 1e-6);
  const Scenario back = ParseScenario(FormatScenario(s), "back.toml", ".");
  EXPECT_EQ(back.config.controller.estimator, EstimatorKind::kKalman);
  EXPECT_EQ(*back.config.controller.process_noise, *s.config.controller.process_noise);
  EXPECT_EQ(*back.config.controller.measurement_noise, *s.config.controller.measurement_noise);
  // every preset printed reads back with its estimator (filters; the
  // swing-up's filters-kalman)
  for (const char* name : {"fig3", "fig6", "fig7", "fig7-literal", "fig8", "swingup"}) {
    const Scenario p = ParseScenario(FormatScenario(PresetScenario(name)), name, ".");
    EXPECT_EQ(p.config.controller.estimator, std::string(name) == "swingup"
                                                 ? EstimatorKind::kFiltersThenKalman
                                                 : EstimatorKind::kFilters)
        << name;
  }
  // and each kind by its name
  for (const char* kind : {"filters", "kalman", "ekf", "tvkf", "filters-kalman"}) {
    const Scenario k = ParseScenario(
        fmt::format("preset = \"fig7\"\n[estimator]\nkind = \"{}\"\n", kind), "k.toml", ".");
    EXPECT_EQ(ToString(k.config.controller.estimator), kind);
    EXPECT_EQ(ParseScenario(FormatScenario(k), "k2.toml", ".").config.controller.estimator,
              k.config.controller.estimator)
        << kind;
  }
  const struct {
    std::string text, says;
  } bad[] = {
      {"[estimator]\nkind = \"luenberger\"\n", "estimator.kind"},
      {"[estimator]\nprocess_noise = [1, 1, 1, 1, 1, -1]\n", "estimator.process_noise"},
      {"[estimator]\nprocess_noise = [1, 1, 1]\n", "estimator.process_noise"},
      {"[estimator]\nmeasurement_noise = [1e-6, 0, 1e-6]\n", "estimator.measurement_noise"},
      {"[estimator]\ngain = 3\n", "gain"},
  };
  for (const auto& b : bad) {
    try {
      (void)ParseScenario(b.text, "bad.toml", ".");
      ADD_FAILURE() << "accepted: " << b.text;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(b.says), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("bad.toml:"), std::string::npos) << e.what();
    }
  }
}

TEST(Estimator, CommandsTakeTheOption) {
  const auto f = cpdip::testing::RunCli("simulate --preset fig7 --json");
  const auto k = cpdip::testing::RunCli("simulate --preset fig7 --estimator kalman --json");
  ASSERT_EQ(f.code, 0) << f.err;
  ASSERT_EQ(k.code, 0) << k.err;
  const nlohmann::json jf = nlohmann::json::parse(f.out), jk = nlohmann::json::parse(k.out);
  EXPECT_LT(jk["rms"]["u_v"].get<double>(), jf["rms"]["u_v"].get<double>());
  bool said = false;
  for (const auto& a : jk["assumptions"])
    said |= a.get<std::string>().starts_with("estimator: kalman");
  EXPECT_TRUE(said) << jk["assumptions"].dump();
  for (const std::string cmd :
       {"simulate --preset fig6", "batch --th1 0:0.1:2 --th2 0:0:1", "roa --preset fig6",
        "montecarlo --preset fig6 --samples 4 --uncertainty link1.mass=5%", "run --preset fig6",
        "codegen controller --out /tmp/x"}) {
    const auto e = cpdip::testing::RunCli(cmd + " --estimator luenberger");
    EXPECT_EQ(e.code, 2) << cmd;
    EXPECT_NE(e.err.find("--estimator luenberger: expected filters"), std::string::npos)
        << cmd << ": " << e.err;
  }
}

// `cpdip study estimator --json`: its keys, its Fig 7 runs equal to
// `simulate --estimator` (a second path through the program), the Kalman
// filter's quieter command, and the basin along Fig 3's ray below 1 (Fig 3's
// start itself falls, as the paper's figure shows).
TEST(Estimator, StudyComparesTheEstimators) {
  const auto r = cpdip::testing::RunCli("study estimator --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["estimators"].size(), 3u);
  ASSERT_EQ(j["cases"].size(), 6u);
  for (const auto& c : j["cases"]) {
    for (const auto& name : j["estimators"]) {
      const auto& x = c["results"][name.get<std::string>()];
      for (const char* key : {"x_mm", "th1_deg", "th2_deg", "u_v"}) {
        EXPECT_EQ(x["ranges"][key].size(), 2u) << key;
      }
      EXPECT_TRUE(x.contains("rms_u_v") && x.contains("fell"));
    }
  }
  EXPECT_EQ(j["cases"][2]["noise_scale"].get<double>(), 3.0);
  EXPECT_EQ(j["cases"][3]["noise_scale"].get<double>(), 10.0);
  EXPECT_EQ(j["cases"][3]["noise_variance"][1].get<double>(),
            100.0 * j["cases"][1]["noise_variance"][1].get<double>());
  for (const char* est : {"filters", "kalman"}) {
    const auto s =
        cpdip::testing::RunCli(std::string("simulate --preset fig7 --json --estimator ") + est);
    ASSERT_EQ(s.code, 0) << s.err;
    const nlohmann::json sim = nlohmann::json::parse(s.out);
    EXPECT_EQ(j["cases"][1]["results"][est]["rms_u_v"].get<double>(),
              sim["rms"]["u_v"].get<double>())
        << est;
    EXPECT_EQ(j["cases"][1]["results"][est]["ranges"]["u_v"], sim["ranges"]["u_v"]) << est;
  }
  EXPECT_LT(j["fig7_rms_u_ratio"].get<double>(), 0.5);
  for (const auto& name : j["estimators"]) {
    const auto& b = j["basin"]["results"][name.get<std::string>()];
    EXPECT_GT(b["radius"].get<double>(), 0.0) << name;
    EXPECT_LT(b["radius"].get<double>(), 1.0) << name;
    EXPECT_LE(b["radius"].get<double>(), b["upper"].get<double>()) << name;
  }
}

// The generated C takes the Kalman filter (tests/codegen checks it bit for
// bit), also with a swing-up's plan (compiled here as C99 with the warnings
// as errors: no constant left unused), and refuses the EKF, saying why.
TEST(Estimator, CodegenTakesTheKalmanFilterAndRefusesTheEkf) {
  const auto r = cpdip::testing::RunCli("codegen controller --estimator ekf --out /tmp");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("ekf estimator is not generated"), std::string::npos) << r.err;
  const auto t =
      cpdip::testing::RunCli("codegen controller --preset swingup --estimator tvkf --out /tmp");
  EXPECT_EQ(t.code, 2);
  EXPECT_NE(t.err.find("tvkf estimator is not generated"), std::string::npos) << t.err;
  const std::string dir =
      (std::filesystem::temp_directory_path() / ("cpdip_kf_gen_" + std::to_string(::getpid())))
          .string();
  for (const char* preset : {"fig8", "swingup"}) {
    const auto g = cpdip::testing::RunCli(std::string("codegen controller --preset ") + preset +
                                          " --estimator kalman --name kf --out " + dir);
    ASSERT_EQ(g.code, 0) << g.err;
    const std::string cc =
        "cc -std=c99 -Wall -Wextra -Wpedantic -Werror -c " + dir + "/kf.c -o " + dir + "/kf.o 2>&1";
    EXPECT_EQ(std::system(cc.c_str()), 0) << preset << ": " << cc;
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace cpdip
