// The design path (control/design.hpp) against the pieces it is built from,
// called directly: Lqr and SampledLqr on the model's A, B, the coordinate map
// S, the cost matrix of a given K, and the model names it refuses.

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <limits>
#include <string>

#include "cpdip/control/design.hpp"
#include "cpdip/control/lqr.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/model/circuit.hpp"
#include "cpdip/model/euler_lagrange.hpp"
#include "cpdip/numerics/linear_response.hpp"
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

}  // namespace
}  // namespace cpdip
