// roa, montecarlo, tune (issue 15): the basin's radius against the same loop
// written again here by another method, the plane's cells likewise, the
// Wilson interval against its closed form and its coverage, Monte Carlo on a
// synthetic case with a known rate, and the tuned design against the paper's.

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <random>

#include "cli_run.hpp"
#include "cpdip/control/design.hpp"
#include "cpdip/paper/paper.hpp"
#include "cpdip/paper/presets.hpp"
#include "cpdip/reach/reach.hpp"
#include "cpdip/reach/robustness.hpp"

namespace cpdip {
namespace {

using testing::RunCli;

const State kFig3Direction = (State() << 0.0, -0.3, 0.5, 0.0, 0.0, 0.0).finished();

// The rig's equations of motion by Kane's method, written here without the
// library: M = sum m J'J + the links' inertias, the right side the
// generalised forces of gravity, friction and the cart force less the
// centripetal terms J' m gamma (the library derives them from the Lagrangian
// with Christoffel symbols instead).
State KaneDerivative(const Rig& r, const State& s, double force) {
  const double th1 = s[1], th12 = s[1] + s[2], w1 = s[4], w12 = s[4] + s[5];
  const double l1 = r.link1.com_m, lp1 = r.link1.length_m, l2 = r.link2.com_m;
  const double g = r.gravity_m_per_s2;
  // the centres of mass: p1 = (x - l1 sin th1, l1 cos th1), p2 = (x - Lp1 sin th1 - l2 sin th12,
  // ...)
  Eigen::Matrix<double, 2, 3> j1, j2;
  j1 << 1.0, -l1 * std::cos(th1), 0.0, 0.0, -l1 * std::sin(th1), 0.0;
  j2 << 1.0, -lp1 * std::cos(th1) - l2 * std::cos(th12), -l2 * std::cos(th12), 0.0,
      -lp1 * std::sin(th1) - l2 * std::sin(th12), -l2 * std::sin(th12);
  const Eigen::Vector2d gamma1(l1 * std::sin(th1) * w1 * w1, -l1 * std::cos(th1) * w1 * w1);
  const Eigen::Vector2d gamma2(lp1 * std::sin(th1) * w1 * w1 + l2 * std::sin(th12) * w12 * w12,
                               -lp1 * std::cos(th1) * w1 * w1 - l2 * std::cos(th12) * w12 * w12);
  Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
  m(0, 0) = r.cart.mass_kg;
  m += r.link1.mass_kg * j1.transpose() * j1 + r.link2.mass_kg * j2.transpose() * j2;
  const Eigen::Vector3d e1(0, 1, 0), e12(0, 1, 1);
  m += r.link1.inertia_kg_m2 * e1 * e1.transpose() + r.link2.inertia_kg_m2 * e12 * e12.transpose();
  Eigen::Vector3d rhs(force - r.cart.friction_n_s_per_m * s[3],
                      -r.link1.friction_n_m_s_per_rad * s[4],
                      -r.link2.friction_n_m_s_per_rad * s[5]);
  rhs += j1.transpose() * Eigen::Vector2d(0, -r.link1.mass_kg * g) +
         j2.transpose() * Eigen::Vector2d(0, -r.link2.mass_kg * g);
  rhs -= r.link1.mass_kg * j1.transpose() * gamma1 + r.link2.mass_kg * j2.transpose() * gamma2;
  State d;
  d << s.tail<3>(), m.ldlt().solve(rhs);
  return d;
}

// The ideal loop and the criterion, written again: u = -K x at every 1 ms,
// held over 4 RK4 steps; fallen when a link's absolute angle passes 90 deg
// at a sample; caught when at 10 s both links are within 1 deg and the cart
// within 5 cm.
bool IdealCaughtByHand(const Rig& rig, const Gain& k, const State& x0) {
  State x = x0;
  const double h = 0.25e-3;
  for (int n = 0; n <= 10000; ++n) {
    if (std::abs(x[1]) > std::numbers::pi / 2 || std::abs(x[1] + x[2]) > std::numbers::pi / 2) {
      return false;
    }
    if (n == 10000) break;
    const double u = -(k * x)(0);
    const auto f = [&](const State& z) { return KaneDerivative(rig, z, u); };
    for (int i = 0; i < 4; ++i) {
      const State k1 = f(x), k2 = f(x + 0.5 * h * k1), k3 = f(x + 0.5 * h * k2), k4 = f(x + h * k3);
      x += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
  }
  const double deg = std::numbers::pi / 180.0;
  return std::abs(x[1]) <= deg && std::abs(x[1] + x[2]) <= deg && std::abs(x[0]) <= 0.05;
}

SimulationConfig IdealFig3() {
  SimulationConfig c = Preset("fig3");
  c.ideal = true;
  return JudgedConfig(c, Criterion{});
}

TEST(Basin, KanesEquationsAreTheLibrarysModel) {
  // the hand-written model must be the same physics before it can judge the
  // library's radius: agreement to rounding at random states
  const Rig rig = DefaultRig();
  const EulerLagrangeModel el(rig);
  std::mt19937_64 gen(7);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  for (int i = 0; i < 50; ++i) {
    State s;
    for (int j = 0; j < 6; ++j) s[j] = u(gen);
    const double f = 3.0 * u(gen);
    // rounding of two orders of operations on O(100) accelerations
    EXPECT_LT((KaneDerivative(rig, s, f) - el.Derivative(s, f)).cwiseAbs().maxCoeff(), 1e-10);
  }
}

TEST(Basin, RayRadiusConvergesAndAgreesWithALoopWrittenApart) {
  const SimulationConfig base = IdealFig3();
  LocalExecutor exec(Criterion{}, 0);
  std::vector<RayResult> rs;
  for (double tol : {1e-2, 1e-3, 1e-4}) {
    RayOptions o;
    o.tolerance = tol;
    rs.push_back(RayRadius(base, kFig3Direction, o, exec));
    const RayResult& r = rs.back();
    ASSERT_TRUE(r.bounded);
    ASSERT_FALSE(r.partial);
    EXPECT_LE(r.upper - r.radius, tol * r.upper);
    EXPECT_GT(r.radius, 0.0);
  }
  // converging: every bracket holds the same boundary
  double lo = 0.0, hi = 1e9;
  for (const RayResult& r : rs) {
    lo = std::max(lo, r.radius);
    hi = std::min(hi, r.upper);
  }
  EXPECT_LT(lo, hi);
  // the loop written apart: caught at the radius, not at the upper end
  const RayResult& fine = rs[1];
  const Gain& k = base.controller.K;
  EXPECT_TRUE(IdealCaughtByHand(base.rig, k, fine.radius * kFig3Direction));
  EXPECT_FALSE(IdealCaughtByHand(base.rig, k, fine.upper * kFig3Direction));
  // and every third scale the search tried, away from the boundary, as the
  // library judged it (every third: the hand-written loop is slow under the
  // sanitizers)
  for (std::size_t i = 0; i < fine.tried.size(); i += 3) {
    const auto& [a, v] = fine.tried[i];
    if (std::abs(a - fine.radius) < 0.01 * fine.radius) continue;
    EXPECT_EQ(v.caught, IdealCaughtByHand(base.rig, k, a * kFig3Direction)) << "scale " << a;
  }
}

TEST(Basin, ASmallRayIsAlwaysCaught) {
  // the linear closed loop A - BK is stable (checked here), so a small
  // enough start is caught: the ray's radius is past every scale tried
  const SimulationConfig base = IdealFig3();
  const Linearization lin = EulerLagrangeModel(base.rig).Linearize(Equilibrium::kUpright);
  const Eigen::Matrix<double, 6, 6> acl = lin.A - lin.B * base.controller.K;
  EXPECT_LT(acl.eigenvalues().real().maxCoeff(), 0.0);
  LocalExecutor exec(Criterion{}, 0);
  const RayResult r = RayRadius(base, 1e-3 * kFig3Direction, RayOptions{}, exec);
  EXPECT_FALSE(r.bounded);
  EXPECT_EQ(r.radius, RayOptions{}.max_scale);
}

TEST(Basin, PlaneCellsAreTheRunsFromTheirStates) {
  const SimulationConfig base = IdealFig3();
  PlaneSpec spec;
  spec.first = {-0.4, 0.4};
  spec.second = {-0.3, 0.6};
  spec.grid = {5, 4};
  LocalExecutor exec(Criterion{}, 0);
  const PlaneResult p = PlaneBasin(base, spec, exec);
  ASSERT_EQ(p.first.size(), 5u);
  ASSERT_EQ(p.second.size(), 4u);
  EXPECT_EQ(p.first.front(), -0.4);
  EXPECT_EQ(p.first.back(), 0.4);
  EXPECT_EQ(p.second.back(), 0.6);
  long caught = 0;
  for (std::size_t i = 0; i < 5; ++i) {
    for (std::size_t j = 0; j < 4; ++j) {
      State x0 = State::Zero();
      x0[1] = p.first[i];
      x0[2] = p.second[j];
      const bool by_hand = IdealCaughtByHand(base.rig, base.controller.K, x0);
      EXPECT_EQ(p.cell[i][j].caught, by_hand) << "th1 " << x0[1] << " th2 " << x0[2];
      caught += by_hand ? 1 : 0;
    }
  }
  EXPECT_DOUBLE_EQ(p.fraction_caught, static_cast<double>(caught) / 20.0);
  EXPECT_GT(caught, 0);  // the grid holds upright's neighbourhood
  EXPECT_LT(caught, 20);
}

TEST(MonteCarlo, WilsonIntervalIsItsClosedForm) {
  // Wilson (1927): 0 of 10 gives [0, 0.2775], 5 of 10 [0.2366, 0.7634] at 95%
  // (the printed values are rounded to 4 digits)
  EXPECT_NEAR(Wilson(0, 10).lo, 0.0, 1e-12);
  EXPECT_NEAR(Wilson(0, 10).hi, 0.2775, 5e-5);
  EXPECT_NEAR(Wilson(5, 10).lo, 0.2366, 5e-5);
  EXPECT_NEAR(Wilson(5, 10).hi, 0.7634, 5e-5);
  EXPECT_NEAR(Wilson(10, 10).hi, 1.0, 1e-12);
}

TEST(MonteCarlo, WilsonIntervalCoversAKnownRate) {
  // 2000 synthetic experiments of 50 trials at p = 0.3: the 95% interval's
  // coverage is near 95% (Wilson's at n = 50 stays within 93-97%, Brown, Cai
  // and DasGupta 2001), and 2000 repeats add +-1% (2 sigma)
  std::mt19937_64 gen(11);
  std::bernoulli_distribution trial(0.3);
  int covered = 0;
  for (int e = 0; e < 2000; ++e) {
    long k = 0;
    for (int i = 0; i < 50; ++i) k += trial(gen) ? 1 : 0;
    const WilsonInterval w = Wilson(k, 50);
    covered += (w.lo <= 0.3 && 0.3 <= w.hi) ? 1 : 0;
  }
  EXPECT_GT(covered / 2000.0, 0.92);
  EXPECT_LT(covered / 2000.0, 0.98);
}

// caught exactly when the cart is lighter than 1.2 x nominal: with a +-50%
// uniform draw, P(1 + 0.5 u < 1.2) = P(u < 0.4) = 0.7
class LightCartExecutor final : public Executor {
 public:
  std::vector<Verdict> Run(const std::vector<SimulationConfig>& configs) override {
    std::vector<Verdict> v(configs.size());
    for (std::size_t i = 0; i < v.size(); ++i) {
      v[i].ran = true;
      v[i].caught = configs[i].rig.cart.mass_kg < 1.2 * DefaultRig().cart.mass_kg;
    }
    return v;
  }
  bool stopped() const override { return false; }
};

TEST(MonteCarlo, SyntheticCaseGivesItsKnownRateAndItsCause) {
  MonteCarloOptions o;
  o.samples = 400;
  o.uncertainties = {{"link1.mass", 0.5}, {"cart.mass", 0.5}, {"link2.com", 0.2}};
  o.seed = 3;
  LightCartExecutor exec;
  const MonteCarloResult r = MonteCarlo(Preset("fig6"), o, exec);
  EXPECT_EQ(r.ran, 400);
  EXPECT_LE(r.ci95.lo, 0.7);
  EXPECT_GE(r.ci95.hi, 0.7);
  ASSERT_EQ(r.sensitivity.size(), 3u);
  EXPECT_EQ(r.sensitivity[0].key, "cart.mass");
  EXPECT_LT(r.sensitivity[0].correlation, -0.3);  // heavier: worse
  EXPECT_EQ(r.sensitivity[0].rate_below, 1.0);    // every lighter cart is caught
  // the draws are uniform on [-1, 1]: mean 0 within 4 sigma (sigma = 1/sqrt(3 n))
  double mean = 0.0;
  for (const auto& d : r.draws) mean += d[1] / 400.0;
  EXPECT_LT(std::abs(mean), 4.0 / std::sqrt(3.0 * 400.0));
}

TEST(MonteCarlo, ZeroUncertaintyGivesTheNominalRunsRate) {
  for (double scale : {0.5, 1.2}) {  // one caught, one not (the radius is about 0.85)
    SimulationConfig base = IdealFig3();
    base.controller.x_ref = State::Zero();
    base.x0 = scale * kFig3Direction;
    const bool nominal = IdealCaughtByHand(base.rig, base.controller.K, base.x0);
    MonteCarloOptions o;
    o.samples = 8;
    o.uncertainties = {{"cart.mass", 0.0}, {"link1.com", 0.0}};
    LocalExecutor exec(Criterion{}, 0);
    const MonteCarloResult r = MonteCarlo(base, o, exec);
    EXPECT_EQ(r.success_rate, nominal ? 1.0 : 0.0) << "scale " << scale;
  }
}

TEST(MonteCarlo, RefusesKeysAndWidthsItCannotDraw) {
  const SimulationConfig base = Preset("fig6");
  EXPECT_THROW(ValidateUncertainties(base, {{"cart.colour", 0.1}}), InputError);
  EXPECT_THROW(ValidateUncertainties(base, {{"cart.mass", -0.1}}), InputError);
  EXPECT_THROW(ValidateUncertainties(base, {{"cart.mass", 1.0}}), InputError);  // reaches 0 kg
  EXPECT_THROW(ParseUncertainties("cart.mass", "--uncertainty"), InputError);
  EXPECT_THROW(ParseUncertainties("cart.mass=abc", "--uncertainty"), InputError);
  EXPECT_THROW(ParseUncertainties("cart.mass=0.1,cart.mass=0.2", "--uncertainty"), InputError);
}

// The robustness sweep's rig criteria against the loop written apart (Kane's
// equations, the ideal loop and the criterion by hand): each value's verdict
// is that loop's on the rig with that one key changed, under the nominal K;
// the values are the nominal's +-25% in even steps.
TEST(Robustness, ARigKeysVerdictsAreThoseOfALoopWrittenApart) {
  SimulationConfig base = IdealFig3();
  base.controller.x_ref = State::Zero();
  base.x0 = 0.8 * kFig3Direction;  // near the nominal radius (about 0.85): some values fall
  const std::vector<RobustnessCriterion> cs = SelectCriteria(base, "cart.mass,link2.com");
  ASSERT_EQ(cs.size(), 2u);
  LocalExecutor exec(Criterion{}, 0);
  const int points = 5;
  const RobustnessResult r = Robustness(base, cs, points, exec);
  ASSERT_EQ(r.criteria.size(), 2u);
  double mean = 0.0;
  int differ = 0;
  for (std::size_t c = 0; c < 2; ++c) {
    const RobustnessScore& s = r.criteria[c];
    EXPECT_EQ(s.name, c == 0 ? "cart.mass" : "link2.com");
    const double nominal = c == 0 ? base.rig.cart.mass_kg : base.rig.link2.com_m;
    ASSERT_EQ(s.values.size(), static_cast<std::size_t>(points));
    long caught = 0;
    for (int i = 0; i < points; ++i) {
      // the values: 0.75, 0.875, 1, 1.125, 1.25 of nominal (to rounding)
      EXPECT_NEAR(s.values[i], nominal * (0.75 + 0.125 * i), 1e-15 * nominal) << s.name;
      Rig rig = base.rig;
      (c == 0 ? rig.cart.mass_kg : rig.link2.com_m) = s.values[i];
      const bool by_hand = IdealCaughtByHand(rig, base.controller.K, base.x0);
      EXPECT_EQ(s.verdicts[i].caught, by_hand) << s.name << " = " << s.values[i];
      caught += by_hand;
      differ += by_hand != IdealCaughtByHand(base.rig, base.controller.K, base.x0);
    }
    EXPECT_EQ(s.caught, caught);
    EXPECT_EQ(s.ran, points);
    EXPECT_DOUBLE_EQ(s.score, static_cast<double>(caught) / points);
    mean += s.score / 2.0;
  }
  EXPECT_DOUBLE_EQ(r.overall, mean);
  EXPECT_GT(differ, 0) << "no value changed the verdict: the test would not see a wrong key";
}

// The drive's criteria through the full chain: each value's verdict is that
// of the run built by hand (the drive delay or the command noise set, the
// controller the nominal rig's) and judged by the same criterion; the delay
// runs in whole periods.
TEST(Robustness, TheDrivesCriteriaAreTheirOwnRuns) {
  Criterion crit;
  crit.horizon_s = 3.0;
  const SimulationConfig base = JudgedConfig(Preset("fig7"), crit);
  const std::vector<RobustnessCriterion> cs =
      SelectCriteria(base, "actuator.delay,noise.command,actuator.gain");
  LocalExecutor exec(crit, 0);
  const RobustnessResult r = Robustness(base, cs, 3, exec);
  const double want[3][3] = {{0.0, 0.010, 0.020}, {0.0, 0.5, 1.0}, {0.5, 1.0, 1.5}};
  for (std::size_t c = 0; c < 3; ++c) {
    const RobustnessScore& s = r.criteria[c];
    for (std::size_t i = 0; i < 3; ++i) {
      // (a delay of whole periods: 10 x 1 ms to the rounding of the product)
      EXPECT_NEAR(s.values[i], want[c][i], 1e-15) << s.name;
      SimulationConfig run = base;
      if (c == 0) run.drive_delay_s = want[c][i];
      if (c == 1) run.command_noise_v = want[c][i];
      if (c == 2) run.rig.actuator.newton_per_volt = want[c][i] * base.rig.actuator.newton_per_volt;
      run.controller.model_rig = base.rig;
      const SimulationResult res = Simulate(run);
      EXPECT_EQ(s.verdicts[i].caught, Judge(res, run, crit).caught) << s.name << " " << want[c][i];
    }
  }
  // the nominal points are the nominal run
  const bool nominal = Judge(Simulate(base), base, crit).caught;
  EXPECT_EQ(r.criteria[0].verdicts[0].caught, nominal);
  EXPECT_EQ(r.criteria[2].verdicts[1].caught, nominal);
}

// The controller the sweep runs is the nominal rig's: a Kalman filter is
// designed for the nominal rig, not for the plant it runs on.
TEST(Robustness, TheControllerDoesNotKnowThePlantsRig) {
  SimulationConfig base = Preset("fig7");
  base.controller.estimator = EstimatorKind::kKalman;
  SimulationConfig heavy = DesignedFor(base);
  heavy.rig.cart.mass_kg *= 1.25;
  const ControllerParams nominal = EffectiveControllerParams(base);
  const ControllerParams run = EffectiveControllerParams(heavy);
  EXPECT_EQ(run.estimator_model->Ad, nominal.estimator_model->Ad);
  EXPECT_EQ(run.estimator_model->L, nominal.estimator_model->L);
  // while a rig given to the run itself (no DesignedFor) is designed for
  SimulationConfig told = base;
  told.rig.cart.mass_kg *= 1.25;
  EXPECT_NE(EffectiveControllerParams(told).estimator_model->Ad, nominal.estimator_model->Ad);
}

TEST(Robustness, RefusesWhatItCannotSweep) {
  const SimulationConfig base = Preset("fig6");
  EXPECT_THROW(SelectCriteria(base, "cart.colour"), InputError);
  EXPECT_THROW(SelectCriteria(base, "cart.mass,cart.mass"), InputError);
  EXPECT_THROW(SelectCriteria(base, "cart.mass,"), InputError);
  LocalExecutor exec(Criterion{}, 0);
  EXPECT_THROW(Robustness(base, SelectCriteria(base, "cart.mass"), 1, exec), InputError);
  SimulationConfig weightless = base;
  weightless.rig.link1.com_m = 0.0;  // +-25% of nothing is an empty range
  EXPECT_THROW(Robustness(weightless, SelectCriteria(weightless, "link1.com"), 3, exec),
               InputError);
}

TEST(Tune, BeatsThePapersDesignOnTheSameCriterion) {
  // the full loop (+-10 V, the rig's sensors and filters), a short horizon
  // and one ray to keep the test short; the paper's Q, R is the first design
  Criterion crit;
  crit.horizon_s = 5.0;
  const SimulationConfig base = JudgedConfig(Preset("fig6"), crit);
  TuneObjective obj;
  obj.rays = {kFig3Direction};
  obj.ray.tolerance = 1e-2;
  LocalExecutor exec(crit, 0);
  const TuneResult t = Tune(base, obj, 6, std::nullopt, exec);
  EXPECT_EQ(t.evaluations, 6);
  // the paper's design is eq 29-30's weights on the rig's model
  const Eigen::MatrixXd q = Eigen::Matrix<double, 6, 1>(paper::kQDiagonal.data()).asDiagonal();
  const Gain k_paper =
      DesignGain(base.rig, "el", q, Eigen::MatrixXd::Constant(1, 1, paper::kR), false, 1e-3);
  EXPECT_LT((t.paper.K - k_paper).norm(), 1e-12 * k_paper.norm());
  EXPECT_GT(t.best.objective, t.paper.objective);
  // the best design's score, measured again from its K alone
  SimulationConfig tuned = base;
  tuned.controller.K = t.best.K;
  EXPECT_EQ(RayRadius(tuned, kFig3Direction, obj.ray, exec).radius, t.best.objective);
}

TEST(ReachCli, BadInputIsRefusedByName) {
  struct Case {
    std::string args, says;
  };
  for (const Case& c : std::vector<Case>{
           {"roa --ray=1,2,3", "--ray"},
           {"roa --plane th1,theta", "theta"},
           {"roa --plane th1,th2 --grid 0,5", "--grid"},
           {"roa --plane th1,th2 --range 1:0,0:1", "--range"},
           {"roa --grid 3,3", "--plane"},
           {"roa --tolerance 2", "tolerance"},
           {"roa --horizon -1", "horizon"},
           {"montecarlo --samples 10 --uncertainty cart.colour=0.1", "cart.colour"},
           {"montecarlo --samples 10 --uncertainty cart.mass=-1", "cart.mass"},
           {"montecarlo --samples 0 --uncertainty cart.mass=0.1", "--samples"},
           {"tune --objective basin", "--objective"},
           {"tune --budget 0", "--budget"},
           {"robustness --criteria cart.colour", "cart.colour"},
           {"robustness --criteria cart.mass --points 1", "--points"},
           {"robustness --criteria cart.mass --points 2000", "--points"},
       }) {
    const testing::Result r = RunCli(c.args);
    EXPECT_EQ(r.code, 2) << c.args << "\n" << r.err;
    EXPECT_NE(r.err.find(c.says), std::string::npos) << c.args << "\n" << r.err;
  }
}

TEST(ReachCli, RoaJsonHasTheContractsKeys) {
  const testing::Result r = RunCli(
      "roa --preset fig3 --ideal --plane th1,th2 --range -0.2:0.2,-0.1:0.1 --grid 3,2 "
      "--json");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_TRUE(j.contains("criterion"));
  const nlohmann::json& p = j["plane"];
  EXPECT_EQ(p["axes"], nlohmann::json({"th1", "th2"}));
  EXPECT_EQ(p["th1"].size(), 3u);
  EXPECT_EQ(p["th2"].size(), 2u);
  EXPECT_EQ(p["caught"].size(), 3u);
  EXPECT_EQ(p["caught"][0].size(), 2u);
  EXPECT_EQ(p["caught"][1][0], 1);  // th1 = 0, th2 = -0.1: well inside (radius ~0.85 along Fig 3's)
  EXPECT_TRUE(p["fraction_caught"].is_number());
  EXPECT_TRUE(r.err.empty()) << "no progress bar when stderr is not a terminal: " << r.err;
}

TEST(ReachCli, RobustnessJsonHasTheContractsKeys) {
  const testing::Result r = RunCli(
      "robustness --preset fig3 --ideal --criteria cart.mass,actuator.delay --points 3 "
      "--horizon 2 --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["scenario"], "fig3");
  ASSERT_EQ(j["criteria"].size(), 2u);
  double mean = 0.0;
  for (const nlohmann::json& c : j["criteria"]) {
    for (const char* key : {"name", "values", "caught", "score"}) EXPECT_TRUE(c.contains(key));
    EXPECT_EQ(c["values"].size(), 3u);
    EXPECT_EQ(c["caught"].size(), 3u);
    int caught = 0;
    for (const nlohmann::json& v : c["caught"]) caught += v.get<int>();
    EXPECT_DOUBLE_EQ(c["score"].get<double>(), caught / 3.0);
    mean += c["score"].get<double>() / 2.0;
  }
  EXPECT_EQ(j["criteria"][0]["name"], "cart.mass");
  EXPECT_EQ(j["criteria"][1]["values"], nlohmann::json({0.0, 0.01, 0.02}));
  EXPECT_DOUBLE_EQ(j["overall"].get<double>(), mean);
}

TEST(ReachCli, OutWritesThePlanesCsvAndFigure) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("cpdip_roa_out_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  const testing::Result r = RunCli(
      "roa --preset fig3 --ideal --plane th1,th2 --range -0.3:0.3,-0.3:0.3 --grid 7,5 --out " +
      dir.string());
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string csv = testing::Slurp(dir / "roa_plane.csv");
  EXPECT_EQ(csv.substr(0, csv.find('\n')), "i,j,th1,th2,caught,fell_at_s");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 7 * 5);
  EXPECT_TRUE(nlohmann::json::accept(testing::Slurp(dir / "answer.json")));
  if (std::system("command -v gnuplot >/dev/null 2>&1") == 0) {
    const std::string svg = testing::Slurp(dir / "roa_plane.svg");
    EXPECT_NE(svg.find("<svg"), std::string::npos);
    EXPECT_NE(svg.find("caught"), std::string::npos);
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace cpdip
