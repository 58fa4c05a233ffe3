// The Brayton-Moser form against the Euler-Lagrange model: the same state
// derivative and the same trajectory, the mixed potential's gradient against
// finite differences, the map (q, qd) <-> (i, v) and its domain.

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "cpdip/model/brayton_moser.hpp"
#include "cpdip/numerics/rk4.hpp"
#include "test_support.hpp"

namespace cpdip {
namespace {

using testing::RichRig;

// random states inside the BM domain: |th1| < 1.4, |th1 + th2| < 1.4 (rad)
struct DomainStates {
  std::mt19937_64 gen{31415};
  State Next() {
    std::uniform_real_distribution<double> pos(-1.0, 1.0), ang(-1.4, 1.4), rate(-6.0, 6.0);
    State x;
    const double th1 = ang(gen), th12 = ang(gen);
    x << pos(gen), th1, th12 - th1, rate(gen), rate(gen), rate(gen);
    return x;
  }
};

TEST(BraytonMoser, SameStateDerivativeAsEulerLagrange) {
  for (FrictionModel fm : {FrictionModel::kPhysical, FrictionModel::kPaper}) {
    Rig rig = RichRig();
    rig.friction_model = fm;
    const BraytonMoserModel bm(rig);
    const EulerLagrangeModel& el = bm.mechanics();
    DomainStates draw;
    for (int n = 0; n < 500; ++n) {
      const State x = draw.Next();
      const double force = 3.0 * std::sin(n);
      // the virtual capacitor adds the spring force -x/C1 on the cart (eq 10)
      const State expected = el.Derivative(x, force - x[0] / bm.virtual_capacitance());
      const State got = bm.MechanicalDerivative(x, force);
      // two formulations (a 3x3 Cholesky solve with the Christoffel blocks vs the
      // adjugate with the closed-form bias) of accelerations up to ~2e3:
      // round-off, a few hundred ulps of the largest term
      EXPECT_LT((got - expected).cwiseAbs().maxCoeff(), 1e-12 * (1.0 + expected.norm()))
          << x.transpose();
    }
  }
}

TEST(BraytonMoser, VirtualCapacitorVanishesInTheLimit) {
  // eq 11: with C1 -> infinity the BM motion is the Euler-Lagrange motion
  Rig rig = RichRig();
  State x;
  x << 0.8, 0.2, -0.3, 0.1, 0.4, -0.2;
  double previous = INFINITY;
  for (double c1 : {1e3, 1e6, 1e9}) {
    rig.circuit.virtual_capacitance_f = c1;
    const BraytonMoserModel bm(rig);
    const double diff =
        (bm.MechanicalDerivative(x, 1.0) - bm.mechanics().Derivative(x, 1.0)).norm();
    EXPECT_LT(diff, previous / 500.0);  // falls as 1/C1 (a factor 1000 each step)
    previous = diff;
  }
  // the spring force |x|/C1 = 8e-10 N times |M^-1 e1| <= 13 /kg: 1e-8
  EXPECT_LT(previous, 2e-8);
}

TEST(BraytonMoser, SameTrajectoryWhenSimulated) {
  const BraytonMoserModel bm(RichRig());
  const EulerLagrangeModel& el = bm.mechanics();
  State x0;
  x0 << 0.0, 0.3, -0.4, 0.0, 0.5, -0.5;
  // integrate each form in its own coordinates: EL in (q, qd), BM in (i, v_sigma)
  const double c1 = bm.virtual_capacitance();
  const auto f_el = [&](const State& x) { return el.Derivative(x, 0.2 - x[0] / c1); };
  const auto f_bm = [&](const Vector6& z) {
    BmState s;
    s.i = z.head<3>();
    s.v = z.tail<3>();
    const BmState d = bm.Derivative(s, 0.2);
    Vector6 out;
    out << d.i, d.v;
    return out;
  };
  const auto run = [&](double h, double t_end) {
    State x = x0;
    const BmState z0 = bm.FromMechanical(x0);
    Vector6 z;
    z << z0.i, z0.v;
    for (int k = 0; k < static_cast<int>(std::lround(t_end / h)); ++k) {
      x = Rk4Step(f_el, x, h);
      z = Rk4Step(f_bm, z, h);
    }
    BmState zend;
    zend.i = z.head<3>();
    zend.v = z.tail<3>();
    return (bm.ToMechanical(zend) - x).cwiseAbs().maxCoeff();
  };
  // the pendulum falls over within the 0.3 s, the links stay inside the domain
  const double coarse = run(1e-3, 0.3), fine = run(5e-4, 0.3);
  // the two integrations see different coordinates, so they differ by RK4's
  // own error, O(h^4): small, and shrinking ~16x as h halves
  EXPECT_LT(fine, 1e-8);
  EXPECT_GT(coarse / fine, 8.0);
}

TEST(BraytonMoser, MixedPotentialGradientMatchesFiniteDifferences) {
  const BraytonMoserModel bm(RichRig());
  DomainStates draw;
  for (int n = 0; n < 100; ++n) {
    const BmState z = bm.FromMechanical(draw.Next());
    const double e = 1.7;
    const Vector6 g = bm.MixedPotentialGradient(z, e);
    Vector6 fd;
    const double h = 1e-6;
    for (int k = 0; k < 6; ++k) {
      BmState zp = z, zm = z;
      (k < 3 ? zp.i[k] : zp.v[k - 3]) += h;
      (k < 3 ? zm.i[k] : zm.v[k - 3]) -= h;
      fd[k] = (bm.MixedPotential(zp, e) - bm.MixedPotential(zm, e)) / (2 * h);
    }
    // P is quadratic, so the central difference is exact up to round-off
    // eps |P| / h with |P| ~ 10: 1e-8
    EXPECT_LT((g - fd).cwiseAbs().maxCoeff(), 1e-7);
  }
}

TEST(BraytonMoser, SecondBlockRowIsTheCapacitorLaw) {
  // C(v) dv/dt = T i: dv/dt from BM equals the chain rule on v(q) along qd
  const BraytonMoserModel bm(RichRig());
  DomainStates draw;
  for (int n = 0; n < 100; ++n) {
    const State x = draw.Next();
    const BmState d = bm.Derivative(bm.FromMechanical(x), 0.0);
    const double th12 = x[1] + x[2];
    const Vector3 chain(x[3] / bm.virtual_capacitance(), -bm.k1() * std::cos(x[1]) * x[4],
                        -bm.k2() * std::cos(th12) * (x[4] + x[5]));
    EXPECT_LT((d.v - chain).cwiseAbs().maxCoeff(), 1e-12 * (1 + chain.norm()));
  }
}

TEST(BraytonMoser, CapacitancesAreNegativeAroundUpright) {
  // erratum 5: dq/dv = -1/sqrt(K^2 - v^2), and at upright C = -1/K
  const BraytonMoserModel bm(DefaultRig());
  const Vector3 c = bm.Capacitances(Vector3::Zero());
  EXPECT_DOUBLE_EQ(c[1], -1.0 / bm.k1());
  EXPECT_DOUBLE_EQ(c[2], -1.0 / bm.k2());
  // against a central difference of q(v) = arcsin(-v/K)
  const double v = 0.3 * bm.k1(), h = 1e-6;
  const double fd = (std::asin(-(v + h) / bm.k1()) - std::asin(-(v - h) / bm.k1())) / (2 * h);
  EXPECT_NEAR(bm.Capacitances(Vector3(0, v, 0))[1], fd, 1e-8);  // O(h^2) + eps/h
}

TEST(BraytonMoser, MapRoundTripsInsideTheDomain) {
  const BraytonMoserModel bm(RichRig());
  DomainStates draw;
  for (int n = 0; n < 200; ++n) {
    const State x = draw.Next();
    // arcsin(sin a) loses about 1/cos(a) ulps: at |a| <= 1.4, 6x
    EXPECT_LT((bm.ToMechanical(bm.FromMechanical(x)) - x).cwiseAbs().maxCoeff(), 1e-14);
  }
}

TEST(BraytonMoser, OutsideTheDomainIsAClearError) {
  const BraytonMoserModel bm(DefaultRig());
  State x = State::Zero();
  x[1] = 1.6;
  try {
    bm.FromMechanical(x);
    FAIL();
  } catch (const BmDomainError& e) {
    EXPECT_NE(std::string(e.what()).find("th1 = 1.6 rad"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("|th1| < pi/2"), std::string::npos);
  }
  x[1] = 1.0;
  x[2] = 0.8;
  try {
    bm.MechanicalDerivative(x, 0.0);
    FAIL();
  } catch (const BmDomainError& e) {
    EXPECT_NE(std::string(e.what()).find("th1 + th2 = 1.8 rad"), std::string::npos) << e.what();
  }
  BmState z;
  z.v << 0.0, 2.0 * bm.k1(), 0.0;
  EXPECT_THROW(bm.ToMechanical(z), BmDomainError);
  x.setZero();
  x[0] = std::nan("");
  EXPECT_THROW(bm.FromMechanical(x), BmDomainError);
}

}  // namespace
}  // namespace cpdip
