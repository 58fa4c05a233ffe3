// The swing-up planner (issue 26): its model against the Euler-Lagrange
// model, its collocation's Jacobian against central differences, and a plan
// against an independent integration, the boundary conditions and the limits.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>

#include <Eigen/Eigenvalues>
#include <unsupported/Eigen/MatrixFunctions>
#include "cli_run.hpp"
#include "cpdip/control/kalman.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/io/csv_table.hpp"
#include "cpdip/io/rig_file.hpp"
#include "cpdip/io/scenario_file.hpp"
#include "cpdip/model/euler_lagrange.hpp"
#include "cpdip/numerics/dopri.hpp"
#include "cpdip/paper/paper.hpp"
#include "cpdip/paper/presets.hpp"
#include "cpdip/plant/actuator.hpp"
#include "cpdip/sim/simulator.hpp"
#include "cpdip/swingup/catch.hpp"
#include "cpdip/swingup/collocation.hpp"
#include "cpdip/swingup/dynamics.hpp"
#include "cpdip/swingup/plan.hpp"
#include "cpdip/swingup/problem.hpp"
#include "cpdip/swingup/replan.hpp"
#include "cpdip/swingup/setup.hpp"
#include "cpdip/swingup/tracking.hpp"
#include "test_support.hpp"

namespace cpdip {
namespace {

using swingup::DriveModel;
using swingup::HermiteSimpson;
using testing::kPi;

State RandomState(std::mt19937& rng) {
  std::uniform_real_distribution<double> angle(-kPi, kPi), rate(-8.0, 8.0), pos(-0.4, 0.4);
  return State{pos(rng), angle(rng), angle(rng), rate(rng) / 4, rate(rng), rate(rng)};
}

Rig SpeedModeRig() {
  Rig rig = testing::RichRig();
  rig.actuator.model = ActuatorModel::kSpeed;
  return rig;
}

// a second formulation: the library's model with the drive's law of
// plant/actuator.hpp (the force limit set out of reach)
TEST(SwingupDynamics, EqualsTheModelWithTheDrivesLaw) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> volts(-10.0, 10.0);
  for (const Rig& rig : {testing::RichRig(), SpeedModeRig()}) {
    const EulerLagrangeModel model(rig);
    const DriveModel drive = DriveModel::Of(model);
    const Actuator actuator{rig.actuator};
    for (int i = 0; i < 200; ++i) {
      const State x = RandomState(rng);
      const double u = volts(rng);
      const State expected = model.Derivative(x, actuator.Force(u, x[3]));
      const State got = drive.Derivative<double>(x, u);
      // the same arithmetic but for SLEEF's sin/cos (1 ULP) against the
      // standard library's and the order of a few sums: a few ULP of the
      // largest term, which stays below 1e3 at these states
      for (int j = 0; j < 6; ++j)
        EXPECT_NEAR(got[j], expected[j], 1e-11 * (1.0 + std::abs(expected[j])))
            << "state " << i << " row " << j;
    }
  }
}

// the transcription's variables at random states and commands, and T
std::vector<double> RandomVariables(const HermiteSimpson& hs, std::mt19937& rng, double duration) {
  std::vector<double> z(hs.NumVars());
  for (int k = 0; k <= hs.intervals(); ++k) {
    for (const int base :
         {HermiteSimpson::Knot(k), k < hs.intervals() ? HermiteSimpson::Mid(k) : -1}) {
      if (base < 0) continue;
      const State x = RandomState(rng);
      for (int i = 0; i < 6; ++i) z[base + i] = x[i];
      z[base + 6] = std::uniform_real_distribution<double>(-10, 10)(rng);
    }
  }
  z[hs.TimeIndex()] = duration;
  return z;
}

// the Jacobian IPOPT gets against central differences of the defects
void ExpectJacobianMatchesCentralDifferences() {
  const Rig rig = testing::RichRig();
  const DriveModel drive = DriveModel::Of(EulerLagrangeModel(rig));
  const HermiteSimpson hs(drive, 12);
  std::mt19937 rng(11);
  const std::vector<double> z = RandomVariables(hs, rng, 2.5);

  const int nnz = hs.JacobianNonZeros();
  std::vector<int> rows(nnz), cols(nnz);
  std::vector<double> values(nnz);
  hs.JacobianPattern(rows.data(), cols.data());
  hs.JacobianValues(z.data(), values.data());
  Eigen::MatrixXd analytic = Eigen::MatrixXd::Zero(hs.NumDefects(), hs.NumVars());
  for (int e = 0; e < nnz; ++e) analytic(rows[e], cols[e]) += values[e];

  // step 1e-6: truncation ~ h^2 |f'''| ~ 1e-11, rounding ~ eps |g| / h ~
  // 1e-9 for defects of order 10; entries of order up to ~1e2
  const double step = 1e-6;
  std::vector<double> gp(hs.NumDefects()), gm(hs.NumDefects());
  double worst = 0.0;
  for (int j = 0; j < hs.NumVars(); ++j) {
    std::vector<double> zp = z, zm = z;
    zp[j] += step, zm[j] -= step;
    hs.Defects(zp.data(), gp.data());
    hs.Defects(zm.data(), gm.data());
    for (int i = 0; i < hs.NumDefects(); ++i) {
      const double fd = (gp[i] - gm[i]) / (2 * step);
      worst = std::max(worst, std::abs(fd - analytic(i, j)) / (1.0 + std::abs(fd)));
    }
  }
  // every entry of the dense matrix is compared, so a dependence outside
  // the pattern fails too
  EXPECT_LT(worst, 1e-6);
}

// The Hessian of the Lagrangian IPOPT gets, sigma E + lambda' g, against
// central differences of its gradient, sigma grad E + J' lambda (the
// gradient from the Jacobian the test above checks)
void ExpectHessianMatchesCentralDifferences() {
  const Rig rig = testing::RichRig();
  const DriveModel drive = DriveModel::Of(EulerLagrangeModel(rig));
  const HermiteSimpson hs(drive, 6);
  std::mt19937 rng(23);
  const std::vector<double> z = RandomVariables(hs, rng, 2.0);
  const double sigma = 0.7;
  std::vector<double> lambda(hs.NumDefects());
  for (double& l : lambda) l = std::uniform_real_distribution<double>(-1, 1)(rng);

  const int nnz = hs.HessianNonZeros();
  std::vector<int> rows(nnz), cols(nnz);
  std::vector<double> values(nnz);
  hs.HessianPattern(rows.data(), cols.data());
  hs.HessianValues(z.data(), sigma, lambda.data(), values.data());
  const int n = hs.NumVars();
  Eigen::MatrixXd analytic = Eigen::MatrixXd::Zero(n, n);
  for (int e = 0; e < nnz; ++e) {
    ASSERT_GE(rows[e], cols[e]) << "the lower triangle";
    analytic(rows[e], cols[e]) += values[e];
  }
  analytic.triangularView<Eigen::StrictlyUpper>() = analytic.transpose();

  const int jnz = hs.JacobianNonZeros();
  std::vector<int> jr(jnz), jc(jnz);
  hs.JacobianPattern(jr.data(), jc.data());
  const auto gradient = [&](const std::vector<double>& at) {
    std::vector<double> g(n), jv(jnz);
    hs.EnergyGradient(at.data(), g.data());
    for (double& v : g) v *= sigma;
    hs.JacobianValues(at.data(), jv.data());
    for (int e = 0; e < jnz; ++e) g[jc[e]] += jv[e] * lambda[jr[e]];
    return g;
  };
  // step 1e-5 on the gradient: truncation ~ h^2 |f''''| ~ 1e-9, rounding ~
  // eps |grad| / h ~ 1e-9 for gradients of order 100
  const double step = 1e-5;
  double worst = 0.0;
  for (int j = 0; j < n; ++j) {
    std::vector<double> zp = z, zm = z;
    zp[j] += step, zm[j] -= step;
    const std::vector<double> gp = gradient(zp), gm = gradient(zm);
    for (int i = 0; i < n; ++i) {
      const double fd = (gp[i] - gm[i]) / (2 * step);
      worst = std::max(worst, std::abs(fd - analytic(i, j)) / (1.0 + std::abs(fd)));
    }
  }
  // the whole dense matrix is compared, so an entry outside the pattern fails
  EXPECT_LT(worst, 1e-5);
}

// (T is a variable of every problem, fixed by its bounds or free: its
// column and row are checked with the rest)
TEST(SwingupCollocation, HessianEqualsCentralDifferencesOfTheGradient) {
  ExpectHessianMatchesCentralDifferences();
}

TEST(SwingupCollocation, JacobianEqualsCentralDifferences) {
  ExpectJacobianMatchesCentralDifferences();
}

}  // namespace
}  // namespace cpdip

namespace cpdip {
namespace {

// The collocation problem as the planner hands it to IPOPT, built and read
// without IPOPT: its layout (14 N + 7 variables, + 1 for a free T), the
// hanging start and the upright end at 0 V pinned by equal bounds, every
// other point within the limits (LimitsOf's cart travel and drive range),
// T's range when free, the 12 N defect rows bounded to 0, and the cold
// guess (a smooth step of th1 from pi to 0, within its bounds).
TEST(SwingupProblem, ItsBoundsLayoutAndGuessAreTheRequestsWithoutASolver) {
  const Rig rig = DefaultRig();
  const swingup::DriveModel dm = swingup::DriveModel::Of(EulerLagrangeModel(rig));
  swingup::PlanRequest r;
  r.limits = swingup::LimitsOf(rig);
  r.intervals = 20;
  r.min_duration_s = 1.5;
  r.max_duration_s = 6.0;
  for (const bool free_time : {false, true}) {
    SCOPED_TRACE(free_time ? "free T" : "fixed T");
    const swingup::CollocationProblem p =
        swingup::MakeCollocationProblem(dm, r, 3.0, free_time, nullptr);
    const int n = r.intervals;
    ASSERT_EQ(p.NumVars(), 14 * n + 8);  // the points, then T (free or fixed alike)
    EXPECT_EQ(static_cast<int>(p.guess.size()), p.NumVars());
    EXPECT_EQ(p.NumRows(), 12 * n + (p.force_rows ? 2 * n + 1 : 0));
    for (int j = 0; j < 12 * n; ++j) {
      EXPECT_EQ(p.g_lower[j], 0.0);
      EXPECT_EQ(p.g_upper[j], 0.0);
    }
    // knot k at 14 k, midpoint k at 14 k + 7, the last knot at 14 N
    const double hanging[7] = {0.0, std::numbers::pi, 0.0, 0.0, 0.0, 0.0, 0.0};
    for (int i = 0; i < 7; ++i) {
      EXPECT_EQ(p.z_lower[i], hanging[i]) << i;
      EXPECT_EQ(p.z_upper[i], hanging[i]) << i;
      EXPECT_EQ(p.z_lower[14 * n + i], 0.0) << i;  // upright at rest, 0 V
      EXPECT_EQ(p.z_upper[14 * n + i], 0.0) << i;
    }
    const double travel = r.limits.MaxCartTravel();
    for (int point = 1; point < 2 * n; ++point) {  // every knot and midpoint between
      const int at = 7 * point;
      EXPECT_EQ(p.z_lower[at], -travel);
      EXPECT_EQ(p.z_upper[at], travel);
      EXPECT_EQ(p.z_upper[at + 6], p.u_max_v);
      EXPECT_EQ(p.z_lower[at + 6], -p.u_max_v);
      EXPECT_GE(p.z_upper[at + 1], 1e19);  // the angles free (IPOPT's infinity)
    }
    EXPECT_LE(p.u_max_v, r.limits.max_voltage_v);
    // T the last variable: within the range searched, or fixed by equal bounds
    EXPECT_EQ(p.time_index, 14 * n + 7);
    EXPECT_EQ(p.z_lower[p.time_index], free_time ? 1.5 : 3.0);
    EXPECT_EQ(p.z_upper[p.time_index], free_time ? 6.0 : 3.0);
    EXPECT_EQ(p.guess[p.time_index], 3.0);
    // the objective: E for a fixed T; T, with E a tie-break, for the shortest
    EXPECT_EQ(p.time_weight, free_time ? 1.0 : 0.0);
    EXPECT_EQ(p.energy_weight, free_time ? 0.01 / (p.u_max_v * p.u_max_v) : 1.0);
    // the cold guess: th1 from pi down to 0 without a turn back, the rest 0,
    // every value within its bounds
    double previous = std::numbers::pi + 1e-12;
    for (int point = 0; point <= 2 * n; ++point) {
      const double th1 = p.guess[7 * point + 1];
      EXPECT_LE(th1, previous);
      previous = th1;
    }
    EXPECT_EQ(p.guess[1], std::numbers::pi);
    EXPECT_EQ(p.guess[14 * n + 1], 0.0);
    for (int j = 0; j < p.NumVars(); ++j) {
      EXPECT_GE(p.guess[j], p.z_lower[j]) << j;
      EXPECT_LE(p.guess[j], p.z_upper[j]) << j;
    }
    EXPECT_FALSE(p.same_as_warm);
  }
}

// the built-in rig's plan the tests share: 3 s, the links' rates within
// 10 rad/s (a plan the eq 32 filters and the tracking feedback can follow)
const swingup::Plan& BuiltInPlan() {
  static const swingup::Plan plan = [] {
    swingup::PlanRequest r;
    r.limits = swingup::LimitsOf(DefaultRig());
    r.limits.max_link_rate_rad_s = 10.0;
    r.duration_s = 3.0;
    r.intervals = 150;
    return swingup::PlanSwingUp(DefaultRig(), r);
  }();
  return plan;
}

TEST(SwingupPlan, BuiltInRigSwingsUpWithinItsLimits) {
  const swingup::Plan& p = BuiltInPlan();
  ASSERT_TRUE(p.feasible) << p.solver.status;
  EXPECT_EQ(p.duration_s, 3.0);
  // IPOPT's constr_viol_tol is 1e-9 with no bound relaxation
  EXPECT_LT(p.defect_max, 1e-9);
  // within the limits to the solver's tolerance
  EXPECT_LE(p.max_abs_u_v, 10.0 + 1e-8);
  EXPECT_LE(p.max_abs_x_m, 0.4 + 1e-8);
  for (const State& x : p.collocation.x) {
    EXPECT_LE(std::abs(x[4]), 10.0 + 1e-8);
    EXPECT_LE(std::abs(x[5]), 10.0 + 1e-8);
  }
}

TEST(SwingupPlan, SamplesAtTheLoopsPeriodFromHangingToUpright) {
  const swingup::Plan& p = BuiltInPlan();
  ASSERT_TRUE(p.feasible);
  ASSERT_EQ(p.t.size(), 3001u);
  for (std::size_t j = 0; j < p.t.size(); ++j) ASSERT_NEAR(p.t[j], 1e-3 * j, 1e-12);
  // the hanging rest and the upright rest with the cart in the middle,
  // both fixed by the transcription's bounds: exact
  EXPECT_EQ(p.x.front(), (State{0, kPi, 0, 0, 0, 0}));
  EXPECT_EQ(p.x.back(), State::Zero());
  EXPECT_EQ(p.u.back(), 0.0);
  // the held commands within the rig's 10 V (the loop would cut more)
  for (double u : p.u) ASSERT_LE(std::abs(u), 10.0);
}

// between knots the samples are one motion of the model: the positions'
// differences are the trapezoid of the rates, to Ts^3 / 12 times the jerk
// (the plan's angular jerk stays below 1e5 rad/s^3: 1e-9 x 1e5 / 12 < 1e-5
// rad a sample, 1e-2 rad/s in rate). At a knot the samples start afresh from
// the collocation's state; the window test below bounds those steps.
TEST(SwingupPlan, PositionsDifferencesAgreeWithRatesBetweenKnots) {
  const swingup::Plan& p = BuiltInPlan();
  ASSERT_TRUE(p.feasible);
  const double h = p.duration_s / p.collocation.intervals();
  double worst = 0.0;
  for (std::size_t j = 0; j + 1 < p.t.size(); ++j) {
    // the interval each sample was integrated in (t in [k h, (k + 1) h));
    // the last sample is the knot at T itself
    auto interval = [&](double t) { return static_cast<int>(std::floor(t / h + 1e-9)); };
    if (interval(p.t[j]) != interval(p.t[j + 1])) continue;
    for (int i = 0; i < 3; ++i) {
      const double diff = (p.x[j + 1][i] - p.x[j][i]) / 1e-3;
      const double rate = 0.5 * (p.x[j][i + 3] + p.x[j + 1][i + 3]);
      worst = std::max(worst, std::abs(diff - rate));
    }
  }
  EXPECT_LT(worst, 1e-2);
}

// an independent integrator (Dormand-Prince at rtol 1e-10, the plan's u held
// per 1 ms sample as the loop holds it) from every 50 ms of the plan for
// 50 ms: a whole unstable plan cannot be followed open loop, each window can
TEST(SwingupPlan, EveryWindowIsAMotionOfTheModel) {
  const swingup::Plan& p = BuiltInPlan();
  ASSERT_TRUE(p.feasible);
  const EulerLagrangeModel model(DefaultRig());
  const Actuator drive{DefaultRig().actuator};
  const int last = static_cast<int>(p.t.size()) - 1;
  double worst_angle = 0.0, worst_x = 0.0;
  for (int start = 0; start + 50 <= last; start += 50) {
    State x = p.x[start];
    for (int j = start; j < start + 50; ++j) {
      const double u = p.u[j];
      x = DopriIntegrate([&](const State& s) { return model.Derivative(s, drive.Force(u, s[3])); },
                         x, 1e-3);
      const State e = x - p.x[j + 1];
      worst_angle = std::max({worst_angle, std::abs(e[1]), std::abs(e[2])});
      worst_x = std::max(worst_x, std::abs(e[0]));
    }
  }
  // the bound: 1e-3 rad and 1e-3 m
  EXPECT_LT(worst_angle, 1e-3);
  EXPECT_LT(worst_x, 1e-3);
}

TEST(SwingupPlan, AVoltageTooSmallHasNoPlan) {
  swingup::PlanRequest r;
  r.limits = swingup::LimitsOf(DefaultRig());
  // 0.05 N: raising both links takes (m1 l1 + m2 (Lp1 + l2)) 2 g = 1.4 J;
  // 0.05 N gives the 1.3 kg rig's momentum at most 0.15 kg m/s in 3 s, a
  // cart speed of the order of 0.1 m/s, and so of the order of 0.05 N x
  // 0.1 m/s x 3 s = 0.02 J of work: seventy times too little
  r.limits.max_voltage_v = 0.05;
  r.duration_s = 3.0;
  r.intervals = 60;
  const swingup::Plan p = swingup::PlanSwingUp(DefaultRig(), r);
  EXPECT_FALSE(p.feasible) << p.solver.status;
}

// A replan from part of the way along the plan: from a state off it (where
// an estimate would be), warm from the plan at that time, over the time
// left. Its first sample is the state it was planned from and its last the
// upright rest, both fixed by the transcription's bounds (exact); it is a
// motion of the model as the first plan is (the same windows, the same
// independent integrator and bound).
TEST(SwingupPlan, AReplanStartsWhereItWasPlannedFromAndEndsUpright) {
  const swingup::Plan& p = BuiltInPlan();
  ASSERT_TRUE(p.feasible);
  swingup::PlanRequest r;
  r.limits = swingup::LimitsOf(DefaultRig());
  r.limits.max_link_rate_rad_s = 10.0;
  const double t0 = 0.8;
  State from = p.x[800];
  from += (State() << 0.02, 0.03, -0.03, 0.1, 0.1, -0.1).finished();
  r.start = from;
  r.warm_offset_s = t0;
  r.duration_s = p.duration_s - t0;
  r.intervals = 110;
  const swingup::Plan q = swingup::PlanSwingUp(DefaultRig(), r, &p);
  ASSERT_TRUE(q.feasible) << q.solver.status;
  EXPECT_EQ(q.x.front(), from);
  EXPECT_EQ(q.x.back(), State::Zero());
  EXPECT_EQ(q.t.size(), 2201u);  // 2.2 s at 1 ms
  const EulerLagrangeModel model(DefaultRig());
  const Actuator drive{DefaultRig().actuator};
  double worst = 0.0;
  for (int start = 0; start + 50 < static_cast<int>(q.t.size()); start += 50) {
    State x = q.x[start];
    for (int j = start; j < start + 50; ++j) {
      const double u = q.u[j];
      x = DopriIntegrate([&](const State& s) { return model.Derivative(s, drive.Force(u, s[3])); },
                         x, 1e-3);
      worst = std::max(worst, (x - q.x[j + 1]).head<3>().cwiseAbs().maxCoeff());
    }
  }
  EXPECT_LT(worst, 1e-3);
  // the warm start is the plan's motion, not a cold guess: fewer iterations
  // than the plan from hanging took
  EXPECT_LT(q.solver.iterations, p.solver.iterations);
  // a replan has its duration given; its warm offset lies on the warm plan
  r.min_time = true;
  EXPECT_THROW(swingup::PlanSwingUp(DefaultRig(), r, &p), InputError);
  r.min_time = false;
  r.warm_offset_s = 5.0;
  EXPECT_THROW(swingup::PlanSwingUp(DefaultRig(), r, &p), InputError);
}

TEST(SwingupPlan, BadRequestsAreInputErrors) {
  swingup::PlanRequest r;
  r.limits = swingup::LimitsOf(DefaultRig());
  r.intervals = 3;
  EXPECT_THROW(swingup::PlanSwingUp(DefaultRig(), r), InputError);
  r.intervals = 50;
  r.duration_s = -1.0;
  EXPECT_THROW(swingup::PlanSwingUp(DefaultRig(), r), InputError);
  r.duration_s = 3.0;
  r.limits.rail_margin_m = 0.6;
  EXPECT_THROW(swingup::PlanSwingUp(DefaultRig(), r), InputError);
}

// ------------------------------------------------------------ the tracking

swingup::TrackingWeights SwingWeights() {
  swingup::TrackingWeights w = swingup::TrackingWeights::Paper();
  w.R = 1.0;  // the swing's R (docs/swingup.md): the paper's 0.01 outruns the filters
  return w;
}

// The zero-order hold of the model's linearisation at (x, u) over Ts,
// written here: A, B by central differences of the Euler-Lagrange model with
// the drive's law (not the planner's AutoDiff model), the hold as the
// exponential of the augmented matrix [[A, B], [0, 0]] Ts.
std::pair<Matrix6, Vector6> IndependentZoh(const Rig& rig, const State& x, double u, double Ts) {
  const EulerLagrangeModel model(rig);
  const Actuator drive{rig.actuator};
  const auto f = [&](const State& s, double v) {
    return State(model.Derivative(s, drive.Force(v, s[3])));
  };
  Eigen::Matrix<double, 7, 7> aug = Eigen::Matrix<double, 7, 7>::Zero();
  const double hx = 1e-6, hu = 1e-5;
  for (int i = 0; i < 6; ++i) {
    State dp = x, dm = x;
    dp[i] += hx;
    dm[i] -= hx;
    aug.block<6, 1>(0, i) = (f(dp, u) - f(dm, u)) / (2 * hx);
  }
  aug.block<6, 1>(0, 6) = (f(x, u + hu) - f(x, u - hu)) / (2 * hu);
  const Eigen::Matrix<double, 7, 7> e = (aug * Ts).exp();
  return {e.block<6, 6>(0, 0), e.block<6, 1>(0, 6)};
}

// The gains along the plan against a recursion written here: A, B by
// central differences of the Euler-Lagrange model with the drive's law (not
// the planner's AutoDiff model), the zero-order hold as the exponential of
// the augmented matrix [[A, B], [0, 0]] Ts, and the Riccati step by hand
// from the same terminal P, itself checked against the DARE's residual.
TEST(SwingupTracking, GainsAreThoseOfAnIndependentRecursion) {
  const swingup::Plan& p = BuiltInPlan();
  ASSERT_TRUE(p.feasible);
  const swingup::TrackingWeights w = SwingWeights();
  const auto schedule = swingup::TrackPlan(DefaultRig(), p, w);
  const std::size_t n = p.x.size() - 1;
  ASSERT_EQ(schedule->K.size(), n);
  ASSERT_EQ(schedule->x.size(), n + 1);
  const auto zoh = [&](const State& x, double u) {
    return IndependentZoh(DefaultRig(), x, u, p.period_s);
  };
  Matrix6 P = swingup::UprightCostToGo(DefaultRig(), w, p.period_s);
  {
    // P solves the upright DARE: P = Q + F'PF - F'PG (R + G'PG)^-1 G'PF
    const auto [F, G] = zoh(State::Zero(), 0.0);
    const Eigen::Matrix<double, 1, 6> GtPF = G.transpose() * P * F;
    const Matrix6 rhs =
        w.Q + F.transpose() * P * F - GtPF.transpose() * GtPF / (w.R + G.dot(P * G));
    // the DARE's residual relative to P: round-off of a well-conditioned solve
    EXPECT_LT((rhs - P).norm() / P.norm(), 1e-9);
  }
  double worst = 0.0;
  for (std::size_t j = n; j-- > 0;) {
    const auto [F, G] = zoh(p.x[j], p.u[j]);
    const Eigen::Matrix<double, 1, 6> GtP = G.transpose() * P;
    const Gain K = (GtP * F) / (w.R + GtP.dot(G));
    P = w.Q + F.transpose() * P * (F - G * K);
    P = 0.5 * (P + P.transpose()).eval();
    worst = std::max(worst, (K - schedule->K[j]).norm() / K.norm());
  }
  // central differences err by ~1e-9 relative (h = 1e-6 on states of order
  // 1, round-off 1e-16 / 1e-6 = 1e-10, truncation h^2 = 1e-12 times the
  // third derivative); 3000 steps of a stable backward recursion keep it
  // within a few orders
  EXPECT_LT(worst, 1e-6);
  // and the stationary end: the last gain is the upright sampled LQR's
  // (P at the end is the DARE's)
}

// The time-varying Kalman filter along the plan ("tvkf") against its
// equations written here with the independent linearisation above: on
// readings about the plan (1 mm and 1 mrad of noise) and commands the
// plant got that differ from the plan's, through the swing and 0.5 s past
// the catch (there the upright model's hold, IndependentZoh at rest). The
// covariance starts at the design's P0 and is propagated by hand.
TEST(SwingupTracking, TheKalmanFilterAlongThePlanIsItsEquations) {
  SimulationConfig c = PresetScenario("swingup").config;
  c.controller.estimator = EstimatorKind::kPlanKalman;
  const ControllerParams p = EffectiveControllerParams(c);
  ASSERT_TRUE(p.tracking && p.estimator_model);
  const TrackingSchedule& s = *p.tracking;
  const EstimatorModel& em = *p.estimator_model;
  const int n = s.samples();
  Controller controller(p);
  testing::PlanReadings reading(s, 1e-3, 38);  // 1 mm, 1 mrad
  Eigen::Vector3d y = reading(0);
  const auto at = [](const Eigen::Vector3d& r) {
    Measurement m;
    m.positions = r;
    return m;
  };
  controller.Reset(at(y));
  State xh;
  xh << y, 0.0, 0.0, 0.0;  // the first period: at rest on the readings
  Matrix6 P = em.P0;
  double u_applied = 0.0, worst = 0.0;
  const auto [Fup, Gup] = IndependentZoh(DefaultRig(), State::Zero(), 0.0, p.period_s);
  for (int k = 0; k < n + 500; ++k) {
    if (k > 0) {
      y = reading(k);
      State xp;
      Matrix6 F;
      if (k <= n) {
        const auto j = static_cast<std::size_t>(k - 1);
        const auto [Fk, Gk] = IndependentZoh(DefaultRig(), s.x[j], s.u[j], p.period_s);
        xp = s.x[j + 1] + Fk * (xh - s.x[j]) + Gk * (u_applied - s.u[j]);
        F = Fk;
      } else {
        xp = Fup * xh + Gup * u_applied;
        F = Fup;
      }
      const Matrix6 Pp = F * P * F.transpose() + em.W;
      const Eigen::Matrix3d S = Pp.topLeftCorner<3, 3>() + em.V;
      const Eigen::Matrix<double, 6, 3> L = Pp.leftCols<3>() * S.inverse();
      xh = xp + L * (y - xp.head<3>());
      Matrix6 IKC = Matrix6::Identity();
      IKC.leftCols<3>() -= L;
      P = IKC * Pp * IKC.transpose() + L * em.V * L.transpose();
    }
    const ControllerOutput out = controller.Step(at(y));
    worst = std::max(worst, (out.estimate - xh).cwiseAbs().maxCoeff());
    // the plant got the plan's command and 0.1 V (standard deviation) more
    u_applied = (k < n ? s.u[static_cast<std::size_t>(k)] : 0.0) + 100.0 * reading.Normal();
    controller.Applied(u_applied);
  }
  // The linearisations differ by ~1e-9 relative (central differences, see
  // above); the estimate's error from it is that times the deviation from
  // the plan (~1e-3) and the filter's gains: ~1e-11 of a state of order 1,
  // 1e-8 leaves room for 5500 periods of accumulation in a stable filter.
  std::printf("worst estimate difference %.3g\n", worst);
  EXPECT_LT(worst, 1e-8);
}

// The ideal loop (exact state, no limits) on the model the plan was made
// for: the plan tracked to the integrator's difference (the plant's RK4 at
// 0.25 ms against the plan's 0.125 ms) and, 10 s after the catch, upright
// to 1e-6 rad (the bound). The catch is eq 31's gain, whose slowest
// closed-loop pair (-1.08 /s, `cpdip lqr --gain`) decays by 5e-3 in 5 s and
// by 2e-5 in 10 s: 5 s leave the plan's end's ~1e-3 at the bound itself
TEST(SwingupTracking, TheIdealLoopEndsUpright) {
  const swingup::Plan& p = BuiltInPlan();
  ASSERT_TRUE(p.feasible);
  const auto schedule = swingup::TrackPlan(DefaultRig(), p, SwingWeights());
  SimulationConfig c = Preset("fig6");
  c.controller.tracking = schedule;
  c.x0 = p.x.front();
  c.duration_s = p.duration_s + 10.0;
  c.ideal = true;
  const SimulationResult r = Simulate(c);
  ASSERT_FALSE(r.fell) << r.fell_reason;
  ASSERT_FALSE(r.tripped) << r.trip_detail;
  double worst = 0.0;
  for (std::size_t k = 0; k < p.x.size(); ++k) {
    worst = std::max({worst, std::abs(r.trajectory[k].x[1] - p.x[k][1]),
                      std::abs(r.trajectory[k].x[2] - p.x[k][2])});
  }
  // the integrators differ by ~1e-4 rad over an interval of the plan; the
  // feedback keeps the sum of them below 1e-2 rad
  EXPECT_LT(worst, 1e-2);
  EXPECT_LT(std::abs(r.final_state[1]), 1e-6);
  EXPECT_LT(std::abs(r.final_state[2]), 1e-6);
  EXPECT_LT(std::abs(r.final_state[0]), 1e-5);
}

SimulationResult FullChainSwing(bool filter_tracking_error) {
  const swingup::Plan& p = BuiltInPlan();
  auto schedule = swingup::TrackPlan(DefaultRig(), p, SwingWeights());
  schedule->filter_tracking_error = filter_tracking_error;
  SimulationConfig c = Preset("fig7");  // the paper's noise, the encoders, the filters, 10 V
  c.controller.tracking = schedule;
  c.x0 = p.x.front();
  c.duration_s = p.duration_s + 5.0;
  return Simulate(c);
}

// The rig's signal chain (encoders, eq 32 filters on the tracking error,
// Fig 7's noise, +-10 V) swings up and balances: the criterion of `roa`
// at T + 5 s (both links within 1 deg, the cart within 5 cm)
TEST(SwingupTracking, TheFullChainEndsBalanced) {
  const SimulationResult r = FullChainSwing(true);
  ASSERT_FALSE(r.fell) << r.fell_reason;
  ASSERT_FALSE(r.tripped) << r.trip_detail;
  EXPECT_LT(std::abs(r.final_state[1]), 1.0 * kPi / 180);
  EXPECT_LT(std::abs(r.final_state[1] + r.final_state[2]), 1.0 * kPi / 180);
  EXPECT_LT(std::abs(r.final_state[0]), 0.05);
}

// Why the filters run on the tracking error: on the readings themselves,
// eq 32's 10 Hz filters lag the swing's rates (about 2 zeta / Wc = 29 ms),
// the feedback acts on stale rates and the cart runs off the rail
TEST(SwingupTracking, FiltersOnTheReadingsLoseThePlan) {
  const SimulationResult r = FullChainSwing(false);
  EXPECT_TRUE(r.fell);
  EXPECT_NE(r.fell_reason.find("rail"), std::string::npos) << r.fell_reason;
}

// ------------------------------------------------------------ the command

// `cpdip swingup plan` as a user runs it: the JSON keys of the issue, the
// CSV at 1 ms from the hanging rest to the upright rest within the limits
TEST(CliSwingup, PlanJsonAndCsvContract) {
  const auto dir = std::filesystem::temp_directory_path() / "cpdip_swingup_cli";
  std::filesystem::create_directories(dir);
  const auto csv = dir / "plan.csv";
  const testing::Result r = testing::RunCli("swingup plan --json --out " + csv.string());
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  for (const char* key :
       {"feasible", "duration_s", "max_abs_u_v", "max_abs_x_m", "defect_max", "solver", "limits"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  for (const char* key : {"status", "iterations", "time_s"}) EXPECT_TRUE(j["solver"].contains(key));
  EXPECT_TRUE(j["feasible"].get<bool>());
  EXPECT_EQ(j["duration_s"].get<double>(), 3.0);
  EXPECT_EQ(j["limits"]["max_voltage_v"].get<double>(), 10.0);
  EXPECT_EQ(j["limits"]["rail_half_travel_m"].get<double>(), 0.5);

  const std::vector<std::string> names = {"t", "x", "th1", "th2", "xd", "th1d", "th2d", "u"};
  const CsvColumns c = ReadCsvColumns(csv, names);
  // trajectory.csv's first columns, in its order
  ASSERT_GE(c.header.size(), 8u);
  for (std::size_t i = 0; i < names.size(); ++i) EXPECT_EQ(c.header[i], names[i]);
  const std::size_t n = c.values[0].size();
  ASSERT_EQ(n, 3001u);
  for (std::size_t k = 0; k < n; ++k) ASSERT_NEAR(c.values[0][k], 1e-3 * k, 5e-7) << k;
  // the hanging rest and the upright rest, cart at x = 0 (the bounds are
  // exact; %.17g reads back exactly)
  const std::vector<double> first = {0, kPi, 0, 0, 0, 0}, last = {0, 0, 0, 0, 0, 0};
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(c.values[1 + i].front(), first[i]) << names[1 + i];
    EXPECT_EQ(c.values[1 + i].back(), last[i]) << names[1 + i];
  }
  // within the rig's limits: 10 V, the rail's 0.5 m less 0.1 m, 10 rad/s
  // (to IPOPT's tolerance; samples between knots by the model's motion,
  // which overshoots a knot's bound by little: 1e-3 of the limit)
  for (std::size_t k = 0; k < n; ++k) {
    ASSERT_LE(std::abs(c.values[7][k]), 10.0 * (1 + 1e-9)) << k;
    ASSERT_LE(std::abs(c.values[1][k]), 0.4 * (1 + 1e-3)) << k;
    ASSERT_LE(std::abs(c.values[5][k]), 10.0 * (1 + 1e-2)) << k;
  }
  // the JSON's peaks are the CSV's (the knots are samples: every 20 ms)
  double peak_x = 0.0;
  for (double x : c.values[1]) peak_x = std::max(peak_x, std::abs(x));
  EXPECT_NEAR(j["max_abs_x_m"].get<double>(), peak_x, 1e-3);
}

// no plan within 3 V: exit 3, the limits that would do, and the planner
// finds a plan at the voltage it names. On 50 intervals (the default 150's
// search is ten solves of a problem three times the size, minutes under the
// sanitizers): what is checked is the search and what it reports, for
// whatever grid the plan is on, and the checks below plan on the same one
TEST(CliSwingup, InfeasibleExitsThreeWithTheNeededLimits) {
  const auto dir = std::filesystem::temp_directory_path() / "cpdip_swingup_cli";
  std::filesystem::create_directories(dir);
  Rig weak = DefaultRig();
  weak.actuator.max_voltage_v = 3.0;
  const auto weak_file = dir / "weak.toml";
  std::ofstream(weak_file) << FormatRig(weak);
  const testing::Result r =
      testing::RunCli("swingup plan --json --intervals 50 --params " + weak_file.string());
  ASSERT_EQ(r.code, 3) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_FALSE(j["feasible"].get<bool>());
  ASSERT_TRUE(j["needed"]["max_voltage_v"].is_number()) << j.dump();
  const double needed = j["needed"]["max_voltage_v"].get<double>();
  EXPECT_GT(needed, 3.0);
  EXPECT_LE(needed, 10.0);  // the built-in 10 V does (the test above)
  Rig enough = weak;
  enough.actuator.max_voltage_v = needed;
  swingup::PlanRequest req;
  req.intervals = 50;
  req.limits = swingup::LimitsOf(enough);
  req.limits.max_link_rate_rad_s = swingup::kTrackableLinkRate;
  EXPECT_TRUE(swingup::PlanSwingUp(enough, req).feasible);
  // each figure holds with the other limit as the rig has it: no rail up to
  // 10x (5 m) serves at 3 V, which the planner confirms at 5 m, and the
  // text says so instead of naming today's rail
  EXPECT_TRUE(j["needed"]["rail_half_travel_m"].is_null()) << j.dump();
  EXPECT_EQ(j["needed"]["rail_searched_m"].get<double>(), 5.0);
  Rig long_rail = weak;
  long_rail.rail.half_travel_m = 5.0;
  swingup::PlanRequest at_3v;
  at_3v.intervals = 50;
  at_3v.limits = swingup::LimitsOf(long_rail);
  at_3v.limits.max_link_rate_rad_s = swingup::kTrackableLinkRate;
  EXPECT_FALSE(swingup::PlanSwingUp(long_rail, at_3v).feasible);
  // and the text form says it too: the search's figures as the command
  // prints them (the same search again through the program would be a
  // minute under the sanitizers), and the command's text form, exit 3
  // without the search
  swingup::NeededLimits n;
  n.max_voltage_v = needed;
  n.max_voltage_searched_v = j["needed"]["max_voltage_searched_v"].get<double>();
  n.rail_searched_m = j["needed"]["rail_searched_m"].get<double>();
  const std::string text = swingup::NeededLimitsText(n, swingup::LimitsOf(weak));
  EXPECT_NE(text.find(fmt::format("actuator.max_voltage >= {:.3g} V (with the rig's rail, 0.5 m)",
                                  needed)),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("no rail.half_travel up to 5 m does (with the rig's 3 V)"), std::string::npos)
      << text;
  const testing::Result t =
      testing::RunCli("swingup plan --no-needed --intervals 50 --params " + weak_file.string());
  EXPECT_EQ(t.code, 3) << t.err;
  EXPECT_NE(t.out.find("no plan within these limits"), std::string::npos) << t.out;
  EXPECT_EQ(t.out.find("what would make one"), std::string::npos) << t.out;
}

TEST(CliSwingup, BadOptionsExitTwo) {
  for (const std::string args :
       {"--duration -1", "--duration 1e9", "--duration 3 --min-time", "--from up", "--intervals 3",
        "--max-link-rate -1", "--max-link-rate nan", "--max-cart-speed 0", "--rail-margin 0.6",
        "--params /nonexistent/rig.toml", "a.toml --params b.toml", "--bogus", "--duration",
        "--voltage-headroom 0", "--voltage-headroom 1.5", "--voltage-headroom nan"}) {
    const testing::Result r = testing::RunCli("swingup plan --no-needed " + args);
    EXPECT_EQ(r.code, 2) << args << "\n" << r.out << r.err;
    EXPECT_FALSE(r.err.empty()) << args;
  }
  EXPECT_EQ(testing::RunCli("swingup").code, 2);
  EXPECT_EQ(testing::RunCli("swingup nothing").code, 2);
  EXPECT_NE(testing::RunCli("swingup plan --voltage-headroom 1.5").err.find("--voltage-headroom"),
            std::string::npos);
}

// --voltage-headroom: the plan within that fraction of the rig's 10 V (the
// preset's 0.8 for 4 s), the limit reported as such
TEST(CliSwingup, TheVoltageHeadroomBoundsThePlan) {
  const testing::Result r =
      testing::RunCli("swingup plan --duration 4 --voltage-headroom 0.8 --no-needed --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_TRUE(j["feasible"].get<bool>());
  EXPECT_EQ(j["limits"]["max_voltage_v"].get<double>(), 0.8 * 10.0);
  // IPOPT's bound met to its tolerance, 1e-9 relative
  EXPECT_LE(j["max_abs_u_v"].get<double>(), 8.0 * (1.0 + 1e-9));
}

// A preset on a rig file is made for it once: the same swing-up as the
// preset on the built-in rig with its rig replaced (and planned again); a
// plant's preset has the swing-up's start without the plan
TEST(SwingupSetup, APresetOnARigIsThePresetWithItsRigReplaced) {
  const Rig strong = LoadRigFile(std::filesystem::path(CPDIP_SOURCE_DIR) / "rigs" / "swingup.toml");
  Scenario replaced = PresetScenario("swingup");
  ReplaceRig(replaced, strong);
  const Scenario made = PresetScenario("swingup", strong);
  ASSERT_TRUE(made.config.controller.tracking);
  EXPECT_EQ(made.config.controller.tracking->x, replaced.config.controller.tracking->x);
  EXPECT_EQ(made.config.controller.tracking->u, replaced.config.controller.tracking->u);
  EXPECT_EQ(made.assumptions, replaced.assumptions);
  EXPECT_EQ(made.config.x0, replaced.config.x0);
  EXPECT_EQ(made.config.duration_s, replaced.config.duration_s);
  const SimulationConfig plant = Preset("swingup", strong, /*plan=*/false);
  EXPECT_FALSE(plant.controller.tracking);
  EXPECT_EQ(plant.x0, made.config.x0);
}

// `cpdip simulate --preset swingup` on the built-in rig and on
// rigs/swingup.toml (the built-in rig with a 2 N/V drive, and otherwise
// key for key the built-in one): both swing up and end balanced, and the
// JSON says how far the run strayed from its plan
TEST(CliSwingup, SimulatePresetSwingsUpOnBothRigs) {
  const Rig strong = LoadRigFile(std::filesystem::path(CPDIP_SOURCE_DIR) / "rigs" / "swingup.toml");
  Rig expected = DefaultRig();
  expected.actuator.newton_per_volt = 2.0;
  EXPECT_EQ(FormatRig(strong, false).substr(FormatRig(strong, false).find("[cart]")),
            FormatRig(expected, false).substr(FormatRig(expected, false).find("[cart]")));
  for (const std::string& params :
       {std::string(), " --params " + std::string(CPDIP_SOURCE_DIR) + "/rigs/swingup.toml"}) {
    const testing::Result r = testing::RunCli("simulate --preset swingup --json" + params);
    ASSERT_EQ(r.code, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_FALSE(j["fell"].get<bool>()) << params << j["fell_reason"];
    EXPECT_FALSE(j["tripped"].get<bool>()) << params << j["trip_detail"];
    ASSERT_TRUE(j["swingup"].is_object()) << params;
    EXPECT_TRUE(j["swingup"]["balanced"].get<bool>()) << params << j["swingup"].dump();
    EXPECT_EQ(j["swingup"]["plan_duration_s"].get<double>(), swingup::SwingupSpec{}.duration_s);
    // it started hanging: th1 went from 180 deg to 0
    EXPECT_GT(j["ranges"]["th1_deg"][1].get<double>(), 179.0);
    // the tracking error stayed well inside the supervisor's bounds
    EXPECT_LT(j["swingup"]["tracking_error_max"]["th1_rad"].get<double>(), 0.25) << params;
  }
}

}  // namespace
}  // namespace cpdip

// ------------------------------------------------------------ replanning

namespace cpdip {
namespace {

// the preset's plan and schedule, made once for the replanning tests
const swingup::SwingupBuild& PresetBuild() {
  static const swingup::SwingupBuild b = swingup::BuildSwingup(DefaultRig(), {});
  return b;
}

swingup::Replanner PresetReplanner() {
  const swingup::SwingupBuild& b = PresetBuild();
  return swingup::Replanner(DefaultRig(), {}, std::make_shared<const swingup::Plan>(b.plan),
                            b.schedule);
}

// The prediction over the latency against a second integration of the same
// law: Dormand-Prince on the Euler-Lagrange model with the drive of
// plant/actuator.hpp, u = sat(u_j - K_j (x - x_j)) held per period
TEST(SwingupReplan, ThePredictionIsTheModelUnderTheScheduleInUse) {
  const swingup::Replanner rp = PresetReplanner();
  const TrackingSchedule& s = *PresetBuild().schedule;
  const EulerLagrangeModel model(DefaultRig());
  const Actuator drive{DefaultRig().actuator};
  const std::int64_t k = 1200, n = 150;
  const State from = s.x[k] + (State() << 0.01, 0.02, -0.03, 0.05, 0.2, -0.3).finished();
  State x = from;
  for (std::int64_t j = k; j < k + n; ++j) {
    const auto i = static_cast<std::size_t>(j);
    const double u = std::clamp(s.u[i] - s.K[i].dot(x - s.x[i]), -10.0, 10.0);
    x = DopriIntegrate([&](const State& y) { return model.Derivative(y, drive.Force(u, y[3])); }, x,
                       1e-3);
  }
  // RK4 at 0.25 ms against an adaptive integration to 1e-10: both within
  // 1e-6 of the exact motion over 0.15 s of a swing (rates of 10 rad/s)
  EXPECT_LT((rp.Predict(from, k, n) - x).cwiseAbs().maxCoeff(), 1e-6);
  // and from the plan's own state the plan's: its samples are a motion of
  // the model to the interpolation's 1e-3 per 50 ms (EveryWindowIs...), the
  // feedback holding the prediction to the plan over the latency
  EXPECT_LT((rp.Predict(s.x[k], k, n) - s.x[k + n]).head<3>().cwiseAbs().maxCoeff(), 2e-3);
}

// A replanned schedule starts where the estimate is predicted to be when it
// takes effect, ends at the upright rest, and is sampled at the loop's
// period over the horizon that was left
TEST(SwingupReplan, AScheduleStartsAtThePredictedEstimateAndEndsUpright) {
  swingup::Replanner rp = PresetReplanner();
  const TrackingSchedule& first = *PresetBuild().schedule;
  const std::int64_t k = 1000, latency = 100;
  const State estimate = first.x[k] + (State() << 0.02, 0.03, -0.03, 0.1, 0.1, -0.1).finished();
  const std::shared_ptr<const TrackingSchedule> s = rp.Plan(estimate, k, latency);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->x.front(), rp.Predict(estimate, k, latency));  // fixed in the problem: exact
  // the upright rest, fixed in the problem too
  EXPECT_LT(s->x.back().cwiseAbs().maxCoeff(), 1e-12);
  // the horizon left: the first plan's T less the 1.1 s passed, at 1 ms
  const auto n = static_cast<std::int64_t>(first.samples());
  EXPECT_EQ(s->samples(), n - 1100);
  EXPECT_EQ(s->K.size(), s->u.size());
  // nothing left to plan: under the minimum horizon (0.5 s), none
  EXPECT_FALSE(rp.Plan(first.x[n - 400], n - 400, latency));
  State bad = estimate;
  bad[2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(rp.Plan(bad, k, latency));
}

// The switch takes effect in period k + latency / Ts of a replan at k =
// m * interval / Ts, or not at all (a plan IPOPT finds infeasible, or with
// less than the minimum horizon left);
// the ideal loop replanned from the exact state ends upright
TEST(SwingupReplan, TheSwitchIsInThePeriodOfTheLatency) {
  // 0.25 s, not the default 0.1 (one plan costs 4 s under ASan: one run)
  const double latency = 0.25;
  SimulationConfig c = Preset("swingup");
  swingup::SwingupSpec spec;
  spec.replan_interval_s = 1.25;
  spec.replan_latency_s = latency;
  swingup::ApplySwingup(c, spec);
  c.ideal = true;
  c.record = false;
  const SimulationResult r = Simulate(c);
  ASSERT_FALSE(r.fell) << r.fell_reason;
  const std::int64_t wait = std::lround(latency * 1000);
  std::int64_t last = 0;
  for (const std::int64_t at : r.schedule_switches) {
    EXPECT_EQ((at - wait) % 1250, 0) << "a switch in period " << at << ", latency " << latency;
    EXPECT_GT(at, last);
    last = at;
    EXPECT_GE(spec.duration_s - static_cast<double>(at) * 1e-3, spec.min_horizon_s);
  }
  // asked at 1.25, 2.5 and 3.75 s of the 5 s plan (tracked to its end),
  // each with 0.75 s or more left; most take
  ASSERT_EQ(spec.duration_s, 5.0);
  EXPECT_EQ(r.replans, 3);
  EXPECT_GE(r.schedule_switches.size(), 2u);
  // the catch's criterion at T + 5 s, as the tracking's ideal loop
  EXPECT_LT(std::abs(r.final_state[1]), 1e-6);
  EXPECT_LT(std::abs(r.final_state[1] + r.final_state[2]), 1e-6);
}

// Shift is linearity: a filter fed e and shifted by an affine a + s (t -
// t_next) at sample k gives, from then on, what a filter fed e + that affine
// input from its start gives (once the second's start has died away: after
// 2 s the 10 Hz filter's transient is below e^-60 of itself)
TEST(SwingupReplan, AShiftedFilterIsOneThatSawTheShiftedInput) {
  const double Ts = 1e-3, a = 0.03, slope = -0.4;
  DerivativeFilter plain(10.0, 0.7, Ts), shifted(10.0, 0.7, Ts);
  const auto e = [](int j) { return 0.2 * std::sin(3.0 * j * 1e-3) + 1e-3 * std::cos(0.9 * j); };
  const int k = 2000;
  const auto affine = [&](int j) { return a + slope * (j - k) * Ts; };
  plain.Reset(e(0));
  shifted.Reset(e(0) + affine(0));
  for (int j = 0; j < k; ++j) {
    plain.Step(e(j));
    shifted.Step(e(j) + affine(j));
  }
  plain.Shift(a, slope);
  double worst = 0.0;
  for (int j = k; j < k + 500; ++j) {
    worst =
        std::max(worst, std::abs(plain.Step(e(j) + affine(j)) - shifted.Step(e(j) + affine(j))));
  }
  // the two differ by rounding only (outputs of order 1 rad/s)
  EXPECT_LT(worst, 1e-9);
}

// A switch is refused, and the schedule offered kept, where it cannot hold:
// no schedule, the next period outside the one offered, after the catch
TEST(SwingupReplan, ASwitchOutsideItsScheduleIsRefused) {
  const SimulationConfig c = Preset("swingup");
  ControllerParams p = EffectiveControllerParams(c);
  Controller swing(p);
  Measurement m;
  m.positions << 0.0, kPi, 0.0;
  swing.Reset(m);
  for (int j = 0; j < 10; ++j) swing.Step(m);
  EXPECT_EQ(swing.period(), 10);
  std::shared_ptr<const TrackingSchedule> next = p.tracking;       // (one plan: the preset's)
  EXPECT_FALSE(swing.SwitchSchedule(next, 11));                    // starts after the next period
  EXPECT_FALSE(swing.SwitchSchedule(next, 10 - next->samples()));  // ended before it
  EXPECT_TRUE(next);                                               // (kept)
  // the same schedule from period 5 on: the next period is its sample 5
  const State* before = swing.upcoming();
  ASSERT_NE(before, nullptr);
  EXPECT_TRUE(swing.SwitchSchedule(next, 5));
  EXPECT_FALSE(next);  // (taken)
  EXPECT_EQ(*swing.upcoming(), p.tracking->x[5]);
  ControllerParams stationary = p;
  stationary.tracking.reset();
  Controller still(stationary);
  std::shared_ptr<const TrackingSchedule> offered = p.tracking;
  EXPECT_FALSE(still.SwitchSchedule(offered, 0));
  EXPECT_EQ(still.period(), -1);
}

// The rig's signal chain replanned every 0.5 s swings up and balances:
// eq 32's filters on the tracking error go on across each switch
TEST(SwingupReplan, TheFullChainReplannedEndsBalanced) {
  SimulationConfig c = Preset("swingup");
  swingup::SwingupSpec spec;
  spec.replan_interval_s = 0.5;
  swingup::ApplySwingup(c, spec);
  c.record = false;
  const SimulationResult r = Simulate(c);
  ASSERT_FALSE(r.fell) << r.fell_reason;
  ASSERT_FALSE(r.tripped) << r.trip_detail;
  EXPECT_GE(r.schedule_switches.size(), 4u);
  EXPECT_LT(std::abs(r.final_state[1]), 1.0 * kPi / 180);
  EXPECT_LT(std::abs(r.final_state[1] + r.final_state[2]), 1.0 * kPi / 180);
  EXPECT_LT(std::abs(r.final_state[0]), 0.05);
}

// ---------------------------------------------------------------- the early catch

// the preset's swing-up with the early catch, its region found once
struct EarlyCatch {
  SimulationConfig config;
  swingup::CatchRegion region;
};
const EarlyCatch& EarlyCatchSetup() {
  static const EarlyCatch e = [] {
    EarlyCatch e{Preset("swingup"), {}};
    swingup::UseSwingup(e.config, {}, PresetBuild());
    e.region = swingup::FindCatchRegion(e.config, swingup::CatchCriterion());
    e.config.controller.catch_region = e.region.half_widths;
    return e;
  }();
  return e;
}
const SimulationConfig& EarlyCatchConfig() { return EarlyCatchSetup().config; }

bool Inside(const State& x, const State& ref, const State& h) {
  return ((x - ref).cwiseAbs().array() <= h.array()).all();
}

TEST(SwingupCatch, TheLinearBoxLeavesTheLawUnsaturatedAndTheBoxIsAMultipleOfIt) {
  // closed forms on the linear box (the box found over its scale): at each
  // of its 64 vertices the stationary law asks at most max_voltage (|K v|,
  // summed here), and the sampled linear loop is stable; the box found is
  // 1.25^n or 0.7^n times it
  const EarlyCatch& e = EarlyCatchSetup();
  const State& h = e.region.half_widths;
  ASSERT_TRUE((h.array() > 0.0).all()) << h.transpose();
  ASSERT_GT(e.region.scale, 0.0);
  const State linear = h / e.region.scale;
  const ControllerParams p = EffectiveControllerParams(e.config);
  double largest = 0.0;
  for (int s = 0; s < 64; ++s) {
    State v;
    for (int i = 0; i < 6; ++i) v[i] = ((s >> i) & 1) ? linear[i] : -linear[i];
    double u = 0.0;
    for (int i = 0; i < 6; ++i) u += p.K[i] * v[i];
    largest = std::max(largest, std::abs(u));
  }
  EXPECT_LE(largest, p.max_voltage_v * (1 + 1e-9));
  const SampledModel m = SampledUprightModel(e.config.rig, p.period_s);
  const Eigen::MatrixXd A = m.Ad - m.Bd * Eigen::MatrixXd(p.K);
  EXPECT_LT(A.eigenvalues().cwiseAbs().maxCoeff(), 1.0);
  const double grown = std::log(e.region.scale) / std::log(1.25);
  const double shrunk = std::log(e.region.scale) / std::log(0.7);
  EXPECT_TRUE(std::abs(grown - std::round(grown)) < 1e-9 ||
              std::abs(shrunk - std::round(shrunk)) < 1e-9)
      << e.region.scale;
  // 64 runs per size tried: the linear box and each multiple after it
  EXPECT_EQ(e.region.runs % 64, 0);
  // the links within small angles: the linearisation's region (sin th = th
  // within 1%: |th| < 0.25 rad)
  EXPECT_LT(h[1], 0.25);
  EXPECT_LT(h[2], 0.25);
}

TEST(SwingupCatch, EveryStateDrawnInsideTheBoxIsCaughtByTheStationaryLoop) {
  // the region's own check runs its 64 vertices; this runs 24 states drawn
  // uniformly inside (a seed of its own, noise seeds of their own) through
  // the full chain: filters started at rest there, Fig 7's noise, +-10 V,
  // the rail; caught = the simulator's fall verdict never, and both links
  // within 1 deg and the cart within 5 cm after 3 s
  const SimulationConfig& swing = EarlyCatchConfig();
  const State& h = swing.controller.catch_region;
  SimulationConfig base = swing;
  base.controller.tracking = nullptr;
  base.controller.catch_region = State::Zero();
  base.supervisor.tracking_error.reset();
  base.duration_s = 3.0;
  base.record = false;
  std::mt19937_64 rng(20261222);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  std::vector<SimulationConfig> runs;
  for (int n = 0; n < 24; ++n) {
    SimulationConfig c = base;
    for (int i = 0; i < 6; ++i) c.x0[i] = base.controller.x_ref[i] + unit(rng) * h[i];
    c.seed = 1000 + static_cast<std::uint64_t>(n);
    runs.push_back(c);
  }
  const std::vector<SimulationResult> results = SimulateBatch(runs);
  for (std::size_t n = 0; n < results.size(); ++n) {
    const SimulationResult& r = results[n];
    EXPECT_FALSE(r.fell) << n << ": from " << runs[n].x0.transpose() << ": " << r.fell_reason;
    const State& xf = r.final_state;
    EXPECT_LT(std::abs(xf[1]), kPi / 180) << n;
    EXPECT_LT(std::abs(xf[1] + xf[2]), kPi / 180) << n;
    EXPECT_LT(std::abs(xf[0]), 0.05) << n;
  }
}

TEST(SwingupCatch, TheHandOverComesAfterTheFirstEstimateInsideTheBoxAndNotBefore) {
  SimulationConfig c = EarlyCatchConfig();
  c.record = true;
  const SimulationResult r = Simulate(c);
  ASSERT_FALSE(r.fell) << r.fell_reason;
  ASSERT_FALSE(r.tripped) << r.trip_detail;
  ASSERT_TRUE(r.caught_at_s.has_value());
  const State& h = c.controller.catch_region;
  // the first recorded estimate inside the box, recomputed here from the record
  const auto& samples = r.trajectory;
  std::optional<double> first;
  for (const auto& sample : samples) {
    if (Inside(sample.estimated, c.controller.x_ref, h)) {
      first = sample.t;
      break;
    }
  }
  const double end = PresetBuild().schedule->samples() * c.controller.period_s;
  ASSERT_TRUE(first.has_value());
  // inside before the plan's end: the stationary law from the next period
  ASSERT_LT(*first, end);
  EXPECT_NEAR(*r.caught_at_s, *first + c.controller.period_s, 1e-9);
  EXPECT_LT(*r.caught_at_s, end);
  // and it ends balanced
  EXPECT_LT(std::abs(r.final_state[1]), kPi / 180);
  EXPECT_LT(std::abs(r.final_state[1] + r.final_state[2]), kPi / 180);
  EXPECT_LT(std::abs(r.final_state[0]), 0.05);
  // without the early catch, at the plan's end
  SimulationConfig plain = c;
  plain.controller.catch_region = State::Zero();
  plain.record = false;
  const SimulationResult q = Simulate(plain);
  ASSERT_TRUE(q.caught_at_s.has_value());
  EXPECT_NEAR(*q.caught_at_s, end, 1e-9);
}

}  // namespace
}  // namespace cpdip
