// Riccati solvers, LQR, Bryson's rule and the analysis tools against closed
// forms, residuals, limits, simulation, LQR's guaranteed margins, and SciPy.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <random>

#include "cpdip/control/analysis.hpp"
#include "cpdip/control/lqr.hpp"
#include "cpdip/model/euler_lagrange.hpp"
#include "cpdip/numerics/linear_response.hpp"
#include "cpdip/numerics/rk4.hpp"
#include "test_support.hpp"

namespace cpdip {
namespace {

using testing::kEps;

using Eigen::MatrixXd;
using Eigen::VectorXd;

struct Problem {
  MatrixXd A, B, Q, R;
};

Problem Cpdip() {
  const Linearization lin = EulerLagrangeModel(DefaultRig()).Linearize(Equilibrium::kUpright);
  Problem p;
  p.A = lin.A;
  p.B = lin.B;
  p.Q = VectorXd((VectorXd(6) << 10, 100, 2500, 0, 0.1, 0.1).finished()).asDiagonal();
  p.R = MatrixXd::Constant(1, 1, 0.01);
  return p;
}

// seeded random stabilisable problems: Gaussian A (unstable modes included),
// Gaussian B (controllable with probability 1), Q = C^T C + small, R SPD
std::vector<Problem> RandomProblems(int count) {
  std::mt19937_64 gen(4242);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_int_distribution<int> dim(2, 8), inputs(1, 3);
  std::vector<Problem> out;
  for (int k = 0; k < count; ++k) {
    const int n = dim(gen), m = std::min(n, inputs(gen));
    const auto rnd = [&](int r, int c) {
      MatrixXd x(r, c);
      for (int i = 0; i < r; ++i)
        for (int j = 0; j < c; ++j) x(i, j) = g(gen);
      return x;
    };
    Problem p;
    p.A = rnd(n, n);
    p.B = rnd(n, m);
    const MatrixXd c = rnd(n, n);
    p.Q = c.transpose() * c + 0.1 * MatrixXd::Identity(n, n);
    const MatrixXd d = rnd(m, m);
    p.R = d.transpose() * d + MatrixXd::Identity(m, m);
    out.push_back(p);
  }
  return out;
}

bool Hurwitz(const MatrixXd& a) {
  const auto ev = a.eigenvalues();
  for (Eigen::Index i = 0; i < ev.size(); ++i)
    if (ev[i].real() >= 0) return false;
  return true;
}

TEST(Lqr, DoubleIntegratorClosedForm) {
  MatrixXd a(2, 2), b(2, 1);
  a << 0, 1, 0, 0;
  b << 0, 1;
  const LqrResult r = Lqr(a, b, MatrixXd::Identity(2, 2), MatrixXd::Identity(1, 1));
  // K = [1, sqrt 3], P = [[sqrt 3, 1], [1, sqrt 3]] (Drake's test, 1e-10 there)
  EXPECT_NEAR(r.K(0, 0), 1.0, 10 * kEps);
  EXPECT_NEAR(r.K(0, 1), std::sqrt(3.0), 10 * kEps);
  EXPECT_NEAR(r.P(0, 0), std::sqrt(3.0), 10 * kEps);
  EXPECT_NEAR(r.P(0, 1), 1.0, 10 * kEps);
  // closed loop s^2 + sqrt(3) s + 1: natural frequency 1, damping sqrt(3)/2
  for (const Pole& p : ClosedLoopPoles(a, b, r.K)) {
    EXPECT_NEAR(p.natural_frequency, 1.0, 1e-14);
    EXPECT_NEAR(p.damping, std::sqrt(3.0) / 2.0, 1e-14);
  }
}

TEST(Riccati, ScalarCareAndDareClosedForms) {
  std::mt19937_64 gen(7);
  std::uniform_real_distribution<double> u(-3.0, 3.0), pos(0.1, 5.0);
  for (int k = 0; k < 50; ++k) {
    const double a = u(gen), b = pos(gen) * (k % 2 ? 1 : -1), q = pos(gen), r = pos(gen);
    // CARE 2 a p - p^2 b^2 / r + q = 0, the positive root
    const double pc = r * (a + std::sqrt(a * a + b * b * q / r)) / (b * b);
    const auto m = [](double v) { return MatrixXd::Constant(1, 1, v); };
    EXPECT_NEAR(SolveCare(m(a), m(b), m(q), m(r)).P(0, 0), pc, 1e-13 * pc);  // a few ulps
    // DARE b^2 p^2 + (r - a^2 r - q b^2) p - q r = 0, the positive root
    const double h = r - a * a * r - q * b * b;
    const double pd = (-h + std::sqrt(h * h + 4 * b * b * q * r)) / (2 * b * b);
    EXPECT_NEAR(SolveDare(m(a), m(b), m(q), m(r)).P(0, 0), pd, 1e-12 * pd);
  }
}

TEST(Riccati, ResidualAtRoundOffOnTheCpdipAndRandomSystems) {
  const Problem c = Cpdip();
  const RiccatiSolution s = SolveCare(c.A, c.B, c.Q, c.R);
  EXPECT_LE(s.relative_residual, 1e-12);  // issue 4's bound (SB02OD: ~1e-10 here)
  const ZeroOrderHold d = DiscretizeZoh(c.A, c.B, 1e-3);
  EXPECT_LE(SolveDare(d.Phi, d.Gamma, c.Q, c.R).relative_residual, 1e-11);
  int n = 0;
  for (const Problem& p : RandomProblems(200)) {
    const LqrResult r = Lqr(p.A, p.B, p.Q, p.R);
    // round-off of the Schur form scaled by the problem's conditioning: the
    // seeded set stays two orders below 1e-12
    EXPECT_LE(r.relative_residual, 1e-12) << "problem " << n;
    EXPECT_TRUE(Hurwitz(p.A - p.B * r.K)) << "problem " << n;
    // the DARE on the same plant sampled at 0.1 s (what the DARE is for here)
    const ZeroOrderHold zd = DiscretizeZoh(p.A, p.B, 0.1);
    const RiccatiSolution dr = SolveDare(zd.Phi, zd.Gamma, p.Q, p.R);
    EXPECT_LE(dr.relative_residual, 1e-11) << "problem " << n;
    ++n;
  }
}

TEST(Lqr, DiscreteGainTendsToContinuousGainAsThePeriodShrinks) {
  const Problem c = Cpdip();
  const MatrixXd kc = Lqr(c.A, c.B, c.Q, c.R).K;
  double previous = std::numeric_limits<double>::infinity();
  for (double ts : {1e-2, 1e-3, 1e-4}) {
    // per-sample weights: J_d ~ J_c / Ts, so K_d -> K_c with an O(Ts) error
    const double diff = (SampledLqr(c.A, c.B, c.Q, c.R, ts).K - kc).norm() / kc.norm();
    EXPECT_LT(diff, previous / 5.0) << ts;  // about tenfold per decade
    previous = diff;
  }
  EXPECT_LT(previous, 1e-2);
}

TEST(Lqr, CostToGoEqualsTheIntegralAlongTheClosedLoop) {
  const Problem c = Cpdip();
  const LqrResult r = Lqr(c.A, c.B, c.Q, c.R);
  VectorXd x0(6);
  x0 << 0.0, -0.3, 0.5, 0.0, 0.0, 0.0;  // the paper's Fig 3 initial condition
  // integrate [x; J], Jdot = x^T Q x + u^T R u with u = -K x, by RK4
  const MatrixXd ac = c.A - c.B * r.K;
  const MatrixXd w = c.Q + r.K.transpose() * c.R * r.K;
  const auto f = [&](const VectorXd& z) {
    VectorXd d(7);
    d.head(6) = ac * z.head(6);
    d[6] = z.head(6).dot(w * z.head(6));
    return d;
  };
  VectorXd z = VectorXd::Zero(7);
  z.head(6) = x0;
  // the fastest closed-loop pole is ~ -300/s: h = 1e-4 keeps RK4 accurate to
  // ~1e-10; 20 s is where the slowest mode (-0.8/s) has decayed by e^-16
  for (int k = 0; k < 200000; ++k) z = Rk4Step(f, z, 1e-4);
  const double expected = x0.dot(r.P * x0);
  EXPECT_NEAR(z[6], expected, 1e-7 * expected);
  EXPECT_LT(z.head(6).norm(), 1e-6);
  // the cost matrix of the same K by the Lyapunov equation is P itself
  EXPECT_LT((CostMatrixOfGain(c.A, c.B, r.K, c.Q, c.R).value() - r.P).norm(), 1e-9 * r.P.norm());
}

TEST(Lqr, GuaranteedMarginsHold) {
  // Kalman's inequality |1 + L(jw)| >= 1 gives PM >= 60 deg and an unbounded
  // upper gain margin for every continuous LQR loop with one input
  std::vector<Problem> problems = {Cpdip()};
  for (const Problem& p : RandomProblems(40)) {
    if (p.B.cols() == 1) problems.push_back(p);
  }
  for (const Problem& p : problems) {
    const LqrResult r = Lqr(p.A, p.B, p.Q, p.R);
    const Margins m = LoopMargins(p.A, p.B, r.K);
    EXPECT_TRUE(m.closed_loop_stable);
    EXPECT_FALSE(m.gain_upper.has_value()) << *m.gain_upper;
    if (m.phase_deg) {
      EXPECT_GE(*m.phase_deg, 60.0 - 1e-6);
    }
    EXPECT_GE(m.min_return_difference, 1.0 - 1e-9);
    if (m.gain_lower) {
      EXPECT_LE(*m.gain_lower, 0.5 + 1e-9);  // gain reduction to 1/2 is safe
    }
  }
}

TEST(Margins, GainMarginsPutAPoleOnTheStabilityBoundary) {
  // the paper's rig-tuned K (eq 31) on the mechanical model: not optimal for
  // any Q, R we know, so its margins are not guaranteed; check them against
  // the closed-loop eigenvalues at the margin gains
  const Problem c = Cpdip();
  MatrixXd k(1, 6);
  k << 31.6228, -152.2980, -363.5368, 28.6113, -40.1372, -25.3043;
  const Margins m = LoopMargins(c.A, c.B, k);
  ASSERT_TRUE(m.closed_loop_stable);
  ASSERT_TRUE(m.gain_lower.has_value());
  const auto max_re = [&](double gain) {
    const auto ev = (c.A - gain * c.B * k).eigenvalues();
    double x = -INFINITY;
    for (Eigen::Index i = 0; i < 6; ++i) x = std::max(x, ev[i].real());
    return x;
  };
  // on the boundary at the margin, stable just inside it, unstable outside
  EXPECT_NEAR(max_re(*m.gain_lower), 0.0, 1e-6);
  EXPECT_LT(max_re(*m.gain_lower * 1.01), 0.0);
  EXPECT_GT(max_re(*m.gain_lower * 0.99), 0.0);
  if (m.gain_upper) {
    EXPECT_NEAR(max_re(*m.gain_upper), 0.0, 1e-6);
    EXPECT_GT(max_re(*m.gain_upper * 1.01), 0.0);
  }
}

TEST(Margins, FirstOrderLoopInClosedForm) {
  // plant xdot = x + u, K = 2: L(s) = 2/(s - 1), closed loop s + 1; stable for
  // gains above 1/2 (L(0) = -2), phase margin at |L| = 1, w = sqrt 3: 60 deg
  const MatrixXd a = MatrixXd::Constant(1, 1, 1.0), b = MatrixXd::Constant(1, 1, 1.0),
                 k = MatrixXd::Constant(1, 1, 2.0);
  const Margins m = LoopMargins(a, b, k);
  ASSERT_TRUE(m.gain_lower.has_value());
  EXPECT_NEAR(*m.gain_lower, 0.5, 1e-12);
  EXPECT_FALSE(m.gain_upper.has_value());
  ASSERT_TRUE(m.phase_deg.has_value());
  EXPECT_NEAR(*m.gain_crossover_rad_s, std::sqrt(3.0), 1e-9);  // bisection to 60 halvings
  EXPECT_NEAR(*m.phase_deg, 60.0, 1e-7);
}

TEST(Bryson, PapersErrorsGiveItsWeightsButOne) {
  const BrysonWeights w =
      Bryson({0.3, 0.1, 0.02, std::numeric_limits<double>::infinity(), 1.0, 1.0}, 10.0);
  // erratum 7: 1/0.3^2 = 11.1, where the paper uses 10
  EXPECT_NEAR(w.Q(0, 0), 1.0 / 0.09, 1e-12);
  EXPECT_NEAR(w.Q(1, 1), 100.0, 1e-12);
  EXPECT_NEAR(w.Q(2, 2), 2500.0, 1e-9);
  EXPECT_EQ(w.Q(3, 3), 0.0);  // inf: no weight
  EXPECT_EQ(w.R(0, 0), 0.01);
  EXPECT_THROW(Bryson({0.3, 0.0}, 10.0), InputError);
  EXPECT_THROW(Bryson({0.3, -1.0}, 10.0), InputError);
  EXPECT_THROW(Bryson({0.3}, 0.0), InputError);
}

std::string MessageOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const RiccatiError& e) {
    return e.what();
  }
  return "(accepted)";
}

TEST(Riccati, EveryRefusalNamesItsCause) {
  const Problem c = Cpdip();
  const MatrixXd i2 = MatrixXd::Identity(2, 2), r1 = MatrixXd::Identity(1, 1);
  MatrixXd a2(2, 2), b2(2, 1);
  a2 << 0, 1, 0, 0;
  b2 << 0, 1;
  struct Case {
    std::function<void()> run;
    std::string expect;
  };
  MatrixXd osc(2, 2);  // an undamped oscillator, unobservable with Q = 0
  osc << 0, 1, -1, 0;
  MatrixXd unst(2, 2);  // an unstable mode the input cannot reach
  unst << 1, 0, 0, -1;
  MatrixXd bu(2, 1);
  bu << 0, 1;
  MatrixXd qns = i2;
  qns(0, 1) = 0.5;
  const std::vector<Case> cases = {
      {[&] { SolveCare(c.A, c.B, i2, c.R); }, "mismatched sizes"},
      {[&] { SolveCare(a2, b2, i2, MatrixXd::Constant(1, 1, 0.0)); }, "R is not positive definite"},
      {[&] { SolveCare(a2, b2, i2, MatrixXd::Constant(1, 1, -1.0)); },
       "R is not positive definite"},
      {[&] { SolveCare(a2, b2, -i2, r1); }, "Q is not positive semi-definite"},
      {[&] { SolveCare(a2, b2, qns, r1); }, "Q is not symmetric"},
      {[&] { SolveCare(unst, bu, i2, r1); }, "not stabilisable: the mode lambda = 1"},
      {[&] { SolveCare(osc, b2, MatrixXd::Zero(2, 2), r1); }, "eigenvalues on the imaginary axis"},
      {[&] {
         MatrixXd bad = a2;
         bad(0, 0) = std::nan("");
         SolveCare(bad, b2, i2, r1);
       },
       "finite"},
      {[&] { SolveDare(MatrixXd(unst * 2.0), bu, i2, r1); },
       "not stabilisable: the mode lambda = 2"},
      {[&] {
         MatrixXd rot(2, 2);  // a rotation: both modes on the unit circle
         rot << 0, 1, -1, 0;
         SolveDare(rot, b2, MatrixXd::Zero(2, 2), r1);
       },
       "eigenvalues on the unit circle"},
      {[&] { SolveDare(a2, b2, i2, MatrixXd::Constant(1, 1, 0.0)); }, "R is not positive definite"},
  };
  for (const Case& k : cases) {
    const std::string m = MessageOf(k.run);
    EXPECT_NE(m.find(k.expect), std::string::npos) << "expected \"" << k.expect << "\" in: " << m;
  }
}

// SciPy's solve_continuous_are / solve_discrete_are (Debian python3-scipy) on
// the CPDIP and seeded random problems
TEST(Riccati, AgreesWithScipy) {
  std::vector<std::pair<std::string, Problem>> problems;
  const Problem c = Cpdip();
  problems.push_back({"care", c});
  const ZeroOrderHold d = DiscretizeZoh(c.A, c.B, 1e-3);
  problems.push_back({"dare", {d.Phi, d.Gamma, c.Q, c.R}});
  int k = 0;
  for (const Problem& p : RandomProblems(20)) problems.push_back({k++ % 2 ? "dare" : "care", p});
  nlohmann::json in = nlohmann::json::array();
  const auto mat = [](const MatrixXd& m) {
    nlohmann::json rows = nlohmann::json::array();
    for (Eigen::Index i = 0; i < m.rows(); ++i) {
      nlohmann::json row = nlohmann::json::array();
      for (Eigen::Index j = 0; j < m.cols(); ++j) row.push_back(m(i, j));
      rows.push_back(row);
    }
    return rows;
  };
  for (const auto& [kind, p] : problems) {
    in.push_back(
        {{"kind", kind}, {"A", mat(p.A)}, {"B", mat(p.B)}, {"Q", mat(p.Q)}, {"R", mat(p.R)}});
  }
  const auto dir = std::filesystem::temp_directory_path();
  const auto fin = dir / "cpdip_scipy_in.json", fout = dir / "cpdip_scipy_out.json";
  std::ofstream(fin) << in.dump();
  const std::string cmd = "/usr/bin/python3 " + std::string(CPDIP_SOURCE_DIR) +
                          "/tests/tools/scipy_riccati.py " + fin.string() + " " + fout.string();
  ASSERT_EQ(std::system(cmd.c_str()), 0) << "needs Debian's python3-scipy: " << cmd;
  const auto out = nlohmann::json::parse(std::ifstream(fout));
  for (std::size_t i = 0; i < problems.size(); ++i) {
    const auto& [kind, p] = problems[i];
    const MatrixXd ours =
        kind == "care" ? SolveCare(p.A, p.B, p.Q, p.R).P : SolveDare(p.A, p.B, p.Q, p.R).P;
    MatrixXd theirs(ours.rows(), ours.cols());
    for (Eigen::Index r = 0; r < ours.rows(); ++r)
      for (Eigen::Index s = 0; s < ours.cols(); ++s) theirs(r, s) = out[i][r][s].get<double>();
    // SciPy's own residual is ~1e-10 on the CPDIP (it balances differently and
    // does not refine); the solutions agree to that, scaled by conditioning
    EXPECT_LT((ours - theirs).norm(), 1e-7 * ours.norm()) << kind << " problem " << i;
  }
  std::filesystem::remove(fin);
  std::filesystem::remove(fout);
}

// P(s Q, s R) = s P(Q, R): the DARE scales with its weights. Across 24
// decades (a Kalman filter's dual problem has weights of 1e-13 beside 1e-6),
// each solution equals the scaled one of the unscaled problem to 1e-9 of its
// norm (the problems' own round-off, a thousand ulps of conditioning)
TEST(Riccati, TheDareScalesWithItsWeights) {
  const Problem c = Cpdip();
  const ZeroOrderHold d = DiscretizeZoh(c.A, c.B, 1e-3);
  std::vector<Problem> problems = {{d.Phi, d.Gamma, c.Q, c.R}};
  for (const Problem& p : RandomProblems(6)) {
    const ZeroOrderHold z = DiscretizeZoh(p.A, p.B, 0.1);
    problems.push_back({z.Phi, z.Gamma, p.Q, p.R});
  }
  for (std::size_t i = 0; i < problems.size(); ++i) {
    const Problem& p = problems[i];
    const MatrixXd P1 = SolveDare(p.A, p.B, p.Q, p.R).P;
    for (const double s : {1e-12, 1e-8, 1e-4, 1e4, 1e8, 1e12}) {
      const MatrixXd Ps = SolveDare(p.A, p.B, s * p.Q, s * p.R).P;
      EXPECT_LT((Ps / s - P1).norm(), 1e-9 * P1.norm()) << "problem " << i << ", scale " << s;
    }
  }
}

}  // namespace
}  // namespace cpdip
