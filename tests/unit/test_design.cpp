// The design path (control/design.hpp) against the pieces it is built from,
// called directly: Lqr and SampledLqr on the model's A, B, the coordinate map
// S, the cost matrix of a given K, and the model names it refuses.

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <complex>
#include <limits>
#include <string>
#include <tuple>

#include "cpdip/control/design.hpp"
#include "cpdip/control/lqr.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/model/circuit.hpp"
#include "cpdip/model/euler_lagrange.hpp"
#include "cpdip/numerics/linear_response.hpp"
#include "cpdip/paper/paper.hpp"
#include "cpdip/plant/simulated_plant.hpp"
#include "test_support.hpp"

namespace cpdip {
namespace {

using testing::kEps;

using Eigen::MatrixXd;
using Eigen::VectorXd;
constexpr const char* kModels[] = {"el", "paper-circuit", "exact-circuit"};

MatrixXd PaperQ() {
  return VectorXd((VectorXd(6) << 10, 100, 2500, 0, 0.1, 0.1).finished()).asDiagonal();
}
MatrixXd PaperR() { return MatrixXd::Constant(1, 1, 0.01); }

DesignRequest Request(const DesignModel& m, bool discrete) {
  DesignRequest rq;
  rq.Q = PaperQ();
  rq.R = PaperR();
  rq.discrete = discrete;
  rq.period_s = 1e-3;
  rq.x0 = m.to_mechanical.inverse() *
          (VectorXd(6) << 0.0, -0.3, 0.5, 0.0, 0.0, 0.0).finished();  // Fig 3's start
  return rq;
}

TEST(Design, ModelsAreTheModelsTheyName) {
  const Rig rig = DefaultRig();
  const Linearization lin = EulerLagrangeModel(rig).Linearize(Equilibrium::kUpright);
  const DesignModel el = MakeDesignModel(rig, "el");
  EXPECT_EQ(el.name, "el");
  EXPECT_EQ(el.A, MatrixXd(lin.A));
  EXPECT_EQ(el.B, MatrixXd(lin.B));
  EXPECT_EQ(el.to_mechanical, MatrixXd::Identity(6, 6));
  const Circuit pc = PaperCircuit(rig);
  const DesignModel pm = MakeDesignModel(rig, "paper-circuit");
  EXPECT_EQ(pm.A, MatrixXd(pc.A));
  EXPECT_EQ(pm.to_mechanical, MatrixXd(pc.to_mechanical));
  const Circuit ec = ExactCircuit(EulerLagrangeModel(rig), Equilibrium::kUpright);
  const DesignModel em = MakeDesignModel(rig, "exact-circuit");
  EXPECT_EQ(em.B, MatrixXd(ec.B));
  EXPECT_EQ(em.to_mechanical, MatrixXd(ec.to_mechanical));
}

TEST(Design, RefusesAnUnknownModelNamingItAndTheOption) {
  const Rig rig = DefaultRig();
  for (const auto& [what, expected] :
       {std::pair<const char*, const char*>{nullptr, "--model pendulum: expected"},
        {"controller.model", "controller.model pendulum: expected"}}) {
    try {
      what ? MakeDesignModel(rig, "pendulum", what) : MakeDesignModel(rig, "pendulum");
      ADD_FAILURE() << "no InputError";
    } catch (const InputError& e) {
      const std::string msg = e.what();
      EXPECT_TRUE(msg.starts_with(expected)) << msg;
      for (const char* name : kModels) EXPECT_NE(msg.find(name), std::string::npos) << msg;
    }
  }
  EXPECT_THROW(DesignGain(rig, "pendulum", PaperQ(), PaperR(), false, 1e-3), InputError);
}

TEST(Design, ContinuousReportIsLqrOnTheModelAndItsAnalysis) {
  const Rig rig = DefaultRig();
  for (const char* name : kModels) {
    SCOPED_TRACE(name);
    const DesignModel m = MakeDesignModel(rig, name);
    const DesignReport r = DesignAndAnalyse(m, Request(m, false));
    const LqrResult lq = Lqr(m.A, m.B, PaperQ(), PaperR());
    // the same solver on the same matrices: bit for bit
    EXPECT_EQ(r.K, lq.K);
    ASSERT_TRUE(r.P);
    EXPECT_EQ(*r.P, lq.P);
    ASSERT_TRUE(r.riccati_relative_residual);
    EXPECT_EQ(*r.riccati_relative_residual, lq.relative_residual);
    EXPECT_TRUE(r.designed);
    EXPECT_FALSE(r.discrete);
    EXPECT_FALSE(r.period_s);
    // K_mechanical S = K: one 6x6 inverse and two products, each entry off by
    // a few roundings of |K| times the condition of S (S is 0/+-1, cond <= 3)
    const double cond = m.to_mechanical.norm() * m.to_mechanical.inverse().norm();
    EXPECT_LE((r.K_mechanical * m.to_mechanical - r.K).norm(), 16 * cond * kEps * r.K.norm());
    // LQR's guarantees on a stable closed loop (continuous, one input)
    EXPECT_TRUE(r.margins.closed_loop_stable);
    EXPECT_FALSE(r.margins.gain_upper);  // unbounded upper gain margin
    // Kalman's |1 + L| >= 1, up to the frequency grid's and the Riccati
    // solution's round-off (1e-14 relative residual times the loop's gain)
    EXPECT_GE(r.margins.min_return_difference, 1.0 - 1e-9);
    for (const Pole& p : r.closed_loop_poles) EXPECT_LT(p.value.real(), 0.0);
    EXPECT_EQ(r.controllability.rank, 6);
    ASSERT_TRUE(r.cost_to_go);
    EXPECT_EQ(*r.cost_to_go, r.x0.dot(lq.P * r.x0));
  }
}

TEST(Design, DesignGainIsSampledLqrOnTheMechanicalStateBitForBit) {
  const Rig rig = DefaultRig();
  for (const char* name : kModels) {
    SCOPED_TRACE(name);
    const DesignModel m = MakeDesignModel(rig, name);
    const MatrixXd s_inv = m.to_mechanical.inverse();
    // sampled: what `cpdip lqr --discrete --ts 0.001 --json` prints as K_mechanical
    const Eigen::Matrix<double, 1, 6> kd = DesignGain(rig, name, PaperQ(), PaperR(), true, 1e-3);
    const Eigen::Matrix<double, 1, 6> kd_ref =
        (SampledLqr(m.A, m.B, PaperQ(), PaperR(), 1e-3).K * s_inv).row(0);
    for (int i = 0; i < 6; ++i) EXPECT_EQ(kd(i), kd_ref(i)) << i;
    const DesignReport rd = DesignAndAnalyse(m, Request(m, true));
    for (int i = 0; i < 6; ++i) EXPECT_EQ(rd.K_mechanical(i), kd(i)) << i;
    ASSERT_TRUE(rd.period_s);
    EXPECT_EQ(*rd.period_s, 1e-3);
    for (const Pole& p : rd.closed_loop_poles) EXPECT_LT(std::abs(p.value), 1.0);
    // continuous
    const Eigen::Matrix<double, 1, 6> kc = DesignGain(rig, name, PaperQ(), PaperR(), false, 0.0);
    const Eigen::Matrix<double, 1, 6> kc_ref = (Lqr(m.A, m.B, PaperQ(), PaperR()).K * s_inv).row(0);
    for (int i = 0; i < 6; ++i) EXPECT_EQ(kc(i), kc_ref(i)) << i;
  }
  EXPECT_THROW(DesignGain(rig, "el", PaperQ(), PaperR(), true, 0.0), InputError);
}

TEST(Design, GivenOptimalGainCostsWhatTheRiccatiSolutionSays) {
  const Rig rig = DefaultRig();
  for (bool discrete : {false, true}) {
    SCOPED_TRACE(discrete ? "discrete" : "continuous");
    const DesignModel m = MakeDesignModel(rig, "el");
    const DesignReport designed = DesignAndAnalyse(m, Request(m, discrete));
    DesignRequest rq = Request(m, discrete);
    rq.given_gain = designed.K;
    const DesignReport given = DesignAndAnalyse(m, rq);
    EXPECT_FALSE(given.designed);
    EXPECT_FALSE(given.riccati_relative_residual);
    EXPECT_EQ(given.K, designed.K);
    // the Lyapunov (Stein) equation of the optimal K is the Riccati equation,
    // so the two P differ by the Riccati residual (~1e-15) times the
    // conditioning of the Lyapunov operator of A - B K, whose poles span
    // 1.8..77 1/s; measured 6e-13 (continuous) and 3e-13 (discrete)
    ASSERT_TRUE(given.P && designed.P);
    EXPECT_LE((*given.P - *designed.P).norm(), 1e-10 * designed.P->norm());
    ASSERT_TRUE(given.cost_to_go);
    EXPECT_NEAR(*given.cost_to_go, *designed.cost_to_go, 1e-10 * *designed.cost_to_go);
  }
  // a K that does not stabilise has no cost
  const DesignModel m = MakeDesignModel(rig, "el");
  DesignRequest rq = Request(m, false);
  rq.given_gain = MatrixXd::Ones(1, 6);
  const DesignReport r = DesignAndAnalyse(m, rq);
  EXPECT_FALSE(r.margins.closed_loop_stable);
  EXPECT_FALSE(r.P);
  EXPECT_FALSE(r.cost_to_go);
}

// The sampled loop with the drive's dead time, on a plant whose closed form
// is at hand: an integrator xd = u sampled at T (Phi = 1, Gamma = T) under u
// = -k x with the command acting one period late: x[k+1] = x[k] - T k x[k-1],
// z^2 - z + T k = 0.
TEST(DriveDynamics, ADeadTimeIsAShiftOfTheCommand) {
  const double T = 1e-3, k = 150.0;
  const DriveDynamicsLoop d = SampledLoopWithDrive(MatrixXd::Zero(1, 1), MatrixXd::Ones(1, 1),
                                                   MatrixXd::Constant(1, 1, k), 0.0, 1, T);
  ASSERT_EQ(d.A.rows(), 2);
  const std::complex<double> disc = std::sqrt(std::complex<double>(1.0 - 4.0 * T * k));
  const std::complex<double> want[2] = {0.5 * (1.0 + disc), 0.5 * (1.0 - disc)};
  for (const std::complex<double>& w : want) {
    double nearest = 1e300;
    for (const Pole& p : d.closed_loop_poles) nearest = std::min(nearest, std::abs(p.value - w));
    EXPECT_LT(nearest, 1e-12) << w;
  }
}

// The lag, on the same integrator: x' = v, v' = (u - v) / tau, whose
// zero-order hold is Phi = [[1, tau (1 - e)], [0, e]], Gamma = [T - tau (1 -
// e), 1 - e] with e = exp(-T / tau) (closed form); the loop's poles are the
// eigenvalues of Phi - Gamma [k 0].
TEST(DriveDynamics, ALagIsAStateOfTheDrive) {
  const double T = 1e-3, tau = 0.004, k = 150.0, e = std::exp(-T / tau);
  const DriveDynamicsLoop d = SampledLoopWithDrive(MatrixXd::Zero(1, 1), MatrixXd::Ones(1, 1),
                                                   MatrixXd::Constant(1, 1, k), tau, 0, T);
  MatrixXd phi(2, 2), gamma(2, 1);
  phi << 1.0, tau * (1.0 - e), 0.0, e;
  gamma << T - tau * (1.0 - e), 1.0 - e;
  const MatrixXd m = phi - gamma * (MatrixXd(1, 2) << k, 0.0).finished();
  EXPECT_LT((d.A - d.B * d.K - m).cwiseAbs().maxCoeff(), 1e-13);
  // no lag and no dead time: the design's own sampled loop
  const DesignModel el =
      WithDrive(MakeDesignModel(DefaultRig(), "el"), DefaultRig().actuator, ActuatorModel::kForce);
  const DesignReport r = DesignAndAnalyse(el, Request(el, true));
  const DriveDynamicsLoop none = SampledLoopWithDrive(el.A, el.B, r.K, 0.0, 0, 1e-3);
  ASSERT_EQ(none.closed_loop_poles.size(), r.closed_loop_poles.size());
  for (std::size_t i = 0; i < none.closed_loop_poles.size(); ++i) {
    EXPECT_LT(std::abs(none.closed_loop_poles[i].value - r.closed_loop_poles[i].value), 1e-12);
  }
  EXPECT_THROW(SampledLoopWithDrive(el.A, el.B, r.K, -1.0, 0, 1e-3), InputError);
  EXPECT_THROW(SampledLoopWithDrive(el.A, el.B, r.K, 0.0, -1, 1e-3), InputError);
}

// The augmented linear loop against the simulator's nonlinear plant: eq
// 31's gain on the exact state of the built-in rig with a lag and a dead
// time in its drive, from 0.1 mrad off upright; the simulated state follows
// the linear loop's prediction (the augmented A - B K from rest, the lag's
// voltage and the dead time's commands at 0) to 1e-3 of its largest excursion
// (the nonlinear terms grow with the excursion's square: 2e-5 of it in the
// stable run, 3e-4 in the unstable one; a dead time a period off misses by
// 0.1 and 3.4), for a drive the analysis calls stable (4 ms, 2 periods: it
// decays) and for one it calls unstable (30 ms: it grows; 1 s, while it is
// still small).
TEST(DriveDynamics, TheSampledLoopWithTheDriveIsTheSimulatorsOwn) {
  const MatrixXd K = paper::Eq31Gain();
  for (const auto& [lag, delay, stable] :
       {std::tuple<double, int, bool>{0.004, 2, true}, {0.03, 0, false}}) {
    Rig rig = DefaultRig();
    rig.actuator.lag_s = lag;
    const DesignModel el =
        WithDrive(MakeDesignModel(rig, "el"), rig.actuator, ActuatorModel::kForce);
    const DriveDynamicsLoop d = SampledLoopWithDrive(el.A, el.B, K, lag, delay, 1e-3);
    EXPECT_EQ(d.spectral_radius < 1.0, stable) << lag << " " << d.spectral_radius;
    SimulatedPlantParams p;
    p.rig = rig;
    p.command_delay_periods = delay;
    State x0 = State::Zero();
    x0[1] = 1e-4;
    SimulatedPlant plant(p, x0);
    const MatrixXd M = d.A - d.B * d.K;
    VectorXd z = VectorXd::Zero(M.rows());
    z.head(6) = x0;
    double worst = 0.0, largest = 0.0;
    const int periods = stable ? 2000 : 1000;
    for (int k = 0; k < periods; ++k) {
      const State x = plant.state();
      worst = std::max(worst, (x - z.head(6)).cwiseAbs().maxCoeff());
      largest = std::max(largest, z.head(6).cwiseAbs().maxCoeff());
      plant.Write(-(K * x)(0, 0));
      plant.Advance(1e-3);
      z = M * z;
    }
    EXPECT_LT(worst, 1e-3 * largest) << "lag " << lag << ", delay " << delay;
    // (and the run does what the analysis says)
    const double end = z.head(6).cwiseAbs().maxCoeff();
    EXPECT_EQ(end < x0[1], stable) << end;
  }
}

}  // namespace
}  // namespace cpdip
