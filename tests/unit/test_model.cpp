// The Euler-Lagrange model against independent checks: symmetry and
// definiteness, conservation of energy, the power balance, the skew-symmetry of
// Mdot - 2C, finite differences, the paper's eq 7, and a closed form.

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "cpdip/core/error.hpp"
#include "cpdip/model/euler_lagrange.hpp"
#include "cpdip/numerics/rk4.hpp"
#include "test_support.hpp"

namespace cpdip {
namespace {

using testing::kEps;
using testing::RichRig;

Rig Frictionless(Rig rig) {
  rig.cart.friction_n_s_per_m = 0.0;
  rig.link1.friction_n_m_s_per_rad = 0.0;
  rig.link2.friction_n_m_s_per_rad = 0.0;
  return rig;
}

struct RandomStates {
  std::mt19937_64 gen{20261213};  // fixed seed: every run draws the same states
  State Next() {
    std::uniform_real_distribution<double> pos(-1.0, 1.0), ang(-std::numbers::pi, std::numbers::pi),
        rate(-6.0, 6.0);
    State x;
    x << pos(gen), ang(gen), ang(gen), rate(gen), rate(gen), rate(gen);
    return x;
  }
  double Force() { return std::uniform_real_distribution<double>(-10.0, 10.0)(gen); }
};

TEST(MassMatrix, SymmetricPositiveDefiniteOnRandomStates) {
  for (const Rig& rig : {DefaultRig(), RichRig()}) {
    const EulerLagrangeModel model(rig);
    RandomStates draw;
    for (int n = 0; n < 500; ++n) {
      const Matrix3 m = model.MassMatrix(draw.Next().head<3>());
      EXPECT_EQ(m, m.transpose());  // built symmetric entry by entry: exact
      Eigen::SelfAdjointEigenSolver<Matrix3> eig(m);
      // positive definite with a margin far above round-off (the smallest
      // eigenvalue of this rig's M is about 1e-3 kg m^2)
      EXPECT_GT(eig.eigenvalues().minCoeff(), 1e-6);
    }
  }
}

// eq 7 of the paper, typed in from the paper (point masses)
TEST(MassMatrix, EqualsPaperEq7WithZeroInertia) {
  const Rig rig = DefaultRig();
  ASSERT_EQ(rig.link1.inertia_kg_m2, 0.0);
  const EulerLagrangeModel model(rig);
  const double m0 = rig.cart.mass_kg, m1 = rig.link1.mass_kg, m2 = rig.link2.mass_kg;
  const double l1 = rig.link1.com_m, l2 = rig.link2.com_m, lp1 = rig.link1.length_m;
  RandomStates draw;
  for (int n = 0; n < 200; ++n) {
    const State x = draw.Next();
    const double th1 = x[1], th2 = x[2];
    Matrix3 d;
    d(0, 0) = m0 + m1 + m2;
    d(1, 1) = m1 * l1 * l1 + m2 * lp1 * lp1 + m2 * l2 * l2 + 2 * m2 * lp1 * l2 * std::cos(th2);
    d(2, 2) = m2 * l2 * l2;
    d(0, 1) = d(1, 0) = -((m1 * l1 + m2 * lp1) * std::cos(th1) + m2 * l2 * std::cos(th1 + th2));
    d(0, 2) = d(2, 0) = -m2 * l2 * std::cos(th1 + th2);
    d(1, 2) = d(2, 1) = m2 * l2 * l2 + m2 * lp1 * l2 * std::cos(th2);
    // the model uses the angle-sum identity for cos(th1 + th2): a few ulps of
    // the largest entry (1.311 kg) apart
    EXPECT_LT((model.MassMatrix(x.head<3>()) - d).cwiseAbs().maxCoeff(), 16 * kEps * 1.311);
  }
}

TEST(Coriolis, ChristoffelMatrixTimesRatesEqualsBiasForces) {
  const EulerLagrangeModel model(RichRig());
  RandomStates draw;
  for (int n = 0; n < 200; ++n) {
    const State x = draw.Next();
    const Vector3 q = x.head<3>(), qd = x.tail<3>();
    const Vector3 a = model.CoriolisMatrix(q, qd) * qd, b = model.BiasForces(q, qd);
    // two formulations of the same sum of about ten products: round-off
    EXPECT_LT((a - b).norm(), 1e-13 * (1.0 + b.norm())) << x.transpose();
  }
}

TEST(Coriolis, MdotMinusTwoCIsSkewSymmetric) {
  const EulerLagrangeModel model(RichRig());
  RandomStates draw;
  for (int n = 0; n < 200; ++n) {
    const State x = draw.Next();
    const Vector3 q = x.head<3>(), qd = x.tail<3>();
    // Mdot from a central difference of M along the motion, independent of
    // the analytic dM/dq behind C
    const double h = 1e-5;
    const Matrix3 mdot = (model.MassMatrix(q + h * qd) - model.MassMatrix(q - h * qd)) / (2 * h);
    const Matrix3 s = mdot - 2.0 * model.CoriolisMatrix(q, qd);
    // truncation h^2 |M'''| |qd|^3 / 6 ~ 1e-10 * 216 and round-off eps/h ~ 2e-11:
    // 1e-7 is a hundredfold margin
    EXPECT_LT((s + s.transpose()).cwiseAbs().maxCoeff(), 1e-7) << x.transpose();
  }
}

TEST(Energy, ConservedWithoutFrictionAlongAccurateIntegration) {
  const EulerLagrangeModel model(Frictionless(RichRig()));
  State x0;
  x0 << 0.0, 0.4, -0.7, 0.3, 1.0, -2.0;  // a large, chaotic swing around upright
  const auto f = [&](const State& x) { return model.Derivative(x, 0.0); };
  const auto drift = [&](double h) {
    State x = x0;
    const double e0 = model.TotalEnergy(x0);
    double worst = 0.0;
    for (int i = 0; i < static_cast<int>(std::lround(1.0 / h)); ++i) {
      x = Rk4Step(f, x, h);
      worst = std::max(worst, std::abs(model.TotalEnergy(x) - e0));
    }
    return worst;
  };
  const double coarse = drift(2e-3), fine = drift(1e-3);
  // with F = 0 and D = 0 the only energy change is RK4's error: small...
  EXPECT_LT(fine, 1e-6 * model.TotalEnergy(x0));
  // ...and falling as h^4 (ratio 16 when h halves; 8..32 allows the next order)
  EXPECT_GT(coarse / fine, 8.0);
  EXPECT_LT(coarse / fine, 32.0);
}

TEST(Energy, PowerBalanceWithFrictionAndForce) {
  for (FrictionModel fm : {FrictionModel::kPhysical, FrictionModel::kPaper}) {
    Rig rig = RichRig();
    rig.friction_model = fm;
    const EulerLagrangeModel model(rig);
    RandomStates draw;
    for (int n = 0; n < 200; ++n) {
      const State x = draw.Next();
      const double force = draw.Force();
      const State f = model.Derivative(x, force);
      // dE/dt along the flow by a central difference of E(x + s f)
      const double h = 1e-5 / std::max(1.0, f.norm());
      const double de_dt = (model.TotalEnergy(x + h * f) - model.TotalEnergy(x - h * f)) / (2 * h);
      const double expected = force * x[3] - model.DissipatedPower(x);
      // truncation ~ h^2 and round-off eps |E| / h ~ 1e-9 at |f| ~ 500: 1e-6 is
      // well clear of both
      EXPECT_NEAR(de_dt, expected, 1e-6 * std::max(1.0, std::abs(expected))) << x.transpose();
      EXPECT_GE(model.DissipatedPower(x), 0.0);  // D is positive semi-definite
    }
  }
}

TEST(Linearization, MatchesCentralFiniteDifferencesAtEveryEquilibrium) {
  for (FrictionModel fm : {FrictionModel::kPhysical, FrictionModel::kPaper}) {
    Rig rig = RichRig();
    rig.friction_model = fm;
    const EulerLagrangeModel model(rig);
    for (Equilibrium eq : kAllEquilibria) {
      const Linearization lin = model.Linearize(eq);
      // the equilibrium is one: f(x_eq, 0) = 0 to round-off (sin(pi) ~ 1e-16)
      EXPECT_LT(model.Derivative(lin.x_eq, 0.0).norm(), 1e-13);
      const double h = std::cbrt(kEps);  // balances truncation h^2 against round-off eps/h
      Matrix6 a_fd;
      for (int j = 0; j < 6; ++j) {
        const State e = State::Unit(j) * h;
        a_fd.col(j) =
            (model.Derivative(lin.x_eq + e, 0.0) - model.Derivative(lin.x_eq - e, 0.0)) / (2 * h);
      }
      const Vector6 b_fd =
          (model.Derivative(lin.x_eq, h) - model.Derivative(lin.x_eq, -h)) / (2 * h);
      // error ~ eps^(2/3) ~ 4e-11 times the size of f's derivatives (~600):
      // 1e-7 relative to the largest entry leaves a wide margin
      const double scale = std::max(1.0, lin.A.cwiseAbs().maxCoeff());
      EXPECT_LT((a_fd - lin.A).cwiseAbs().maxCoeff(), 1e-7 * scale) << ToString(eq);
      EXPECT_LT((b_fd - lin.B).cwiseAbs().maxCoeff(), 1e-7 * scale) << ToString(eq);
    }
  }
}

// Special case with a closed form: link 2 is a flywheel balanced on the elbow
// (com = 0, inertia I2 > 0). Link 1 and the flywheel's mass form one physical
// pendulum on a cart; the flywheel's absolute angle phi = th1 + th2 obeys
// I2 phidd = -b2 th2d, and the elbow damper pushes back on link 1 with +b2 th2d:
//   (m0+m1+m2) xdd - a cos(th1) th1dd + a sin(th1) th1d^2 = F - c xd
//   -a cos(th1) xdd + J th1dd - g a sin(th1)            = -b1 th1d + b2 th2d
// with a = m1 l1 + m2 Lp1 and J = m1 l1^2 + I1 + m2 Lp1^2.
TEST(ClosedForm, CartWithPhysicalPendulumAndFlywheel) {
  Rig rig = RichRig();
  rig.link2.com_m = 0.0;
  rig.link2.inertia_kg_m2 = 2.0e-4;
  const EulerLagrangeModel model(rig);
  const double mt = rig.cart.mass_kg + rig.link1.mass_kg + rig.link2.mass_kg;
  const double a = rig.link1.mass_kg * rig.link1.com_m + rig.link2.mass_kg * rig.link1.length_m;
  const double j = rig.link1.mass_kg * rig.link1.com_m * rig.link1.com_m + rig.link1.inertia_kg_m2 +
                   rig.link2.mass_kg * rig.link1.length_m * rig.link1.length_m;
  const double g = rig.gravity_m_per_s2, c = rig.cart.friction_n_s_per_m;
  const double b1 = rig.link1.friction_n_m_s_per_rad, b2 = rig.link2.friction_n_m_s_per_rad;
  RandomStates draw;
  for (int n = 0; n < 200; ++n) {
    const State x = draw.Next();
    const double force = draw.Force();
    const double s = std::sin(x[1]), co = std::cos(x[1]);
    // Cramer's rule on the 2x2 system above
    const double m11 = mt, m12 = -a * co, m22 = j;
    const double r1 = force - c * x[3] - a * s * x[4] * x[4];
    const double r2 = -b1 * x[4] + b2 * x[5] + g * a * s;
    const double det = m11 * m22 - m12 * m12;
    const double xdd = (r1 * m22 - m12 * r2) / det;
    const double th1dd = (m11 * r2 - m12 * r1) / det;
    const double th2dd = -b2 * x[5] / rig.link2.inertia_kg_m2 - th1dd;
    const State f = model.Derivative(x, force);
    // a 2x2 against a 3x3 solve of a well-conditioned system: round-off,
    // relative to accelerations of up to ~1e3
    EXPECT_NEAR(f[3], xdd, 1e-12 * (1 + std::abs(xdd)));
    EXPECT_NEAR(f[4], th1dd, 1e-12 * (1 + std::abs(th1dd)));
    EXPECT_NEAR(f[5], th2dd, 1e-12 * (1 + std::abs(th2dd)));
  }
  // linearised about upright without friction, the pendulum's poles are
  // +-sqrt(g a mt / (J mt - a^2)) (cart-pole closed form)
  const EulerLagrangeModel lossless(Frictionless(rig));
  const auto eig = lossless.Linearize(Equilibrium::kUpright).A.eigenvalues();
  double largest = 0.0;
  for (int i = 0; i < 6; ++i) largest = std::max(largest, eig[i].real());
  EXPECT_NEAR(largest, std::sqrt(g * a * mt / (j * mt - a * a)), 1e-10);  // eigen-solver round-off
}

TEST(Linearization, PoleCountsMatchThePhysics) {
  const EulerLagrangeModel model(DefaultRig());
  const auto unstable = [&](Equilibrium eq) {
    const auto eig = model.Linearize(eq).A.eigenvalues();
    int n = 0;
    for (int i = 0; i < 6; ++i) n += eig[i].real() > 1e-9 ? 1 : 0;
    return n;
  };
  // each link that points up adds one unstable mode; the cart's position
  // is a free integrator (a zero pole), never unstable
  EXPECT_EQ(unstable(Equilibrium::kUpright), 2);
  EXPECT_EQ(unstable(Equilibrium::kDown), 0);
  EXPECT_EQ(unstable(Equilibrium::kBottomUpTopDown), 1);
  EXPECT_EQ(unstable(Equilibrium::kBottomDownTopUp), 1);
}

TEST(Linearization, HangingWithoutFrictionOscillatesForever) {
  const EulerLagrangeModel model(Frictionless(RichRig()));
  const auto eig = model.Linearize(Equilibrium::kDown).A.eigenvalues();
  // energy is conserved, so every pole sits on the imaginary axis (to the
  // eigen-solver's round-off on entries of size ~100)
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(eig[i].real(), 0.0, 1e-9);
}

TEST(Friction, PaperModelIsEq5) {
  Rig rig = RichRig();
  rig.friction_model = FrictionModel::kPaper;
  const EulerLagrangeModel model(rig);
  const double b1 = rig.link1.friction_n_m_s_per_rad, b2 = rig.link2.friction_n_m_s_per_rad;
  const Vector3 qd(0.3, 1.1, -0.7);
  const Vector3 tau = -model.DampingMatrix() * qd;
  EXPECT_DOUBLE_EQ(tau[0], -rig.cart.friction_n_s_per_m * qd[0]);
  EXPECT_DOUBLE_EQ(tau[1], -b1 * qd[1] - b2 * (qd[1] - qd[2]));  // eq 5, F_p1
  EXPECT_DOUBLE_EQ(tau[2], -b2 * (qd[2] - qd[1]));               // eq 5, F_p2
}

TEST(Equilibria, NamesRoundTripAndBadNamesAreRefused) {
  for (Equilibrium eq : kAllEquilibria) EXPECT_EQ(ParseEquilibrium(ToString(eq)), eq);
  EXPECT_EQ(ParseEquilibrium("up-up"), Equilibrium::kUpright);
  try {
    ParseEquilibrium("sideways");
    FAIL() << "accepted a bad name";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("\"sideways\""), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("upright"), std::string::npos);
  }
}

}  // namespace
}  // namespace cpdip
