// The steady-state Kalman filter and the LQG loop (issue 29): against SciPy's
// DARE and Octave's dlqe, the separation principle, the estimate's
// convergence at the estimator's poles in closed form, `cpdip kalman`.

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <complex>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <vector>

#include "cli_run.hpp"
#include "cpdip/control/kalman.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/io/rig_file.hpp"
#include "cpdip/paper/paper.hpp"

namespace cpdip {
namespace {

using Eigen::MatrixXd;

struct Problem {
  MatrixXd Ad, Bd, C, W, V;
  double ts;
};

// the rig at the paper's 1 ms with the default noises, at 5 ms, the
// swing-up's rig, and seeded random noises on the paper's rig
std::vector<Problem> Problems() {
  std::vector<Problem> out;
  const auto rig_problem = [&](const Rig& rig, double ts) {
    const SampledModel m = SampledUprightModel(rig, ts);
    const Eigen::Vector3d fig7(1e-6, paper::kFig7LinkNoiseVariance, paper::kFig7LinkNoiseVariance);
    out.push_back({m.Ad, m.Bd, m.C, DefaultProcessNoise(ts).asDiagonal(),
                   DefaultMeasurementNoise(rig, fig7).asDiagonal(), ts});
  };
  rig_problem(DefaultRig(), 1e-3);
  rig_problem(DefaultRig(), 5e-3);
  rig_problem(LoadRigFile(std::string(CPDIP_SOURCE_DIR) + "/rigs/swingup.toml"), 1e-3);
  std::mt19937_64 gen(29);
  std::uniform_real_distribution<double> decade(-2.0, 2.0);
  for (int k = 0; k < 4; ++k) {
    Problem p = out.front();
    for (int i = 0; i < 6; ++i) p.W(i, i) *= std::pow(10.0, decade(gen));
    for (int i = 0; i < 3; ++i) p.V(i, i) *= std::pow(10.0, decade(gen));
    out.push_back(p);
  }
  return out;
}

nlohmann::json Rows(const MatrixXd& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index j = 0; j < m.cols(); ++j) row.push_back(m(i, j));
    rows.push_back(row);
  }
  return rows;
}

MatrixXd FromRows(const nlohmann::json& j) {
  MatrixXd m(static_cast<Eigen::Index>(j.size()), static_cast<Eigen::Index>(j[0].size()));
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index k = 0; k < m.cols(); ++k) m(i, k) = j[i][k].get<double>();
  return m;
}

// P and L equal SciPy's solve_discrete_are on the dual problem and Octave's
// dlqe (octave-control) for the same matrices
TEST(Kalman, EqualsScipysDareAndOctavesDlqe) {
  const std::vector<Problem> problems = Problems();
  nlohmann::json in = nlohmann::json::array();
  for (const Problem& p : problems) {
    in.push_back({{"Ad", Rows(p.Ad)}, {"C", Rows(p.C)}, {"W", Rows(p.W)}, {"V", Rows(p.V)}});
  }
  const auto dir = std::filesystem::temp_directory_path();
  const auto fin = dir / ("cpdip_kalman_in_" + std::to_string(::getpid()) + ".json");
  const auto fout = dir / ("cpdip_kalman_out_" + std::to_string(::getpid()) + ".json");
  std::ofstream(fin) << in.dump();
  const std::string cmd = "/usr/bin/python3 " + std::string(CPDIP_SOURCE_DIR) +
                          "/tests/tools/kalman_reference.py " + fin.string() + " " + fout.string();
  ASSERT_EQ(std::system(cmd.c_str()), 0) << "needs Debian's python3-scipy: " << cmd;
  const auto out = nlohmann::json::parse(std::ifstream(fout));
  for (std::size_t i = 0; i < problems.size(); ++i) {
    const Problem& p = problems[i];
    const KalmanDesign k = DiscreteKalman(p.Ad, p.Bd, p.C, p.W, p.V, p.ts);
    // the covariances span 1e-12 (positions) to 1e-3 (rates): compared in
    // the norm, to 1e-7 of it, the agreement of two backward-stable DARE
    // solvers on a problem this conditioned (the Riccati tests' bound)
    const MatrixXd P = FromRows(out[i]["P"]), L = FromRows(out[i]["L"]);
    EXPECT_LT((k.P - P).norm(), 1e-7 * P.norm()) << "SciPy, problem " << i;
    EXPECT_LT((k.L - L).norm(), 1e-7 * L.norm()) << "SciPy, problem " << i;
    ASSERT_TRUE(out[i].contains("octave")) << "needs Debian's octave-control (scripts/deps.sh)";
    const MatrixXd Po = FromRows(out[i]["octave"]["P"]), Lo = FromRows(out[i]["octave"]["L"]);
    EXPECT_LT((k.P - Po).norm(), 1e-7 * Po.norm()) << "Octave, problem " << i;
    EXPECT_LT((k.L - Lo).norm(), 1e-7 * Lo.norm()) << "Octave, problem " << i;
    // and the filter is stable: every estimator pole inside the unit circle
    for (const Pole& pole : k.estimator_poles) EXPECT_LT(std::abs(pole.value), 1.0);
  }
  std::filesystem::remove(fin);
  std::filesystem::remove(fout);
}

// The LQG loop's 12 poles are the state feedback's 6, eig(Ad - Bd K), and the
// estimator's 6, eig((I - L C) Ad), each to round-off: the largest distance
// of a matched pair under 1e-9 (eigenvalues of moduli near 1 of matrices of
// norm ~10, computed two ways: a few hundred ulps)
TEST(Kalman, SeparationPrincipleTheLqgPolesAreTheUnion) {
  for (const Problem& p : Problems()) {
    const KalmanDesign k = DiscreteKalman(p.Ad, p.Bd, p.C, p.W, p.V, p.ts);
    for (const Gain& K : {Gain(paper::Eq31Gain()), Gain(0.5 * paper::Eq31Gain())}) {
      const LqgAnalysis a = AnalyseLqg(k, K);
      std::vector<std::complex<double>> want;
      for (const Pole& q : ClosedLoopPoles(p.Ad, p.Bd, K, p.ts)) want.push_back(q.value);
      for (const Pole& q : k.estimator_poles) want.push_back(q.value);
      ASSERT_EQ(a.closed_loop_poles.size(), want.size());
      std::vector<bool> used(want.size(), false);
      for (const Pole& q : a.closed_loop_poles) {
        std::size_t best = 0;
        double d = 1e300;
        for (std::size_t j = 0; j < want.size(); ++j) {
          if (!used[j] && std::abs(q.value - want[j]) < d) {
            d = std::abs(q.value - want[j]);
            best = j;
          }
        }
        used[best] = true;
        EXPECT_LT(d, 1e-9) << "pole " << q.value;
      }
    }
  }
}

// With no noise and the exact linear model, the a-priori error e_k = x_k -
// x_k|k-1 obeys e_k = F^k e_0, F = Ad (I - L C), whatever the command: the
// filter run step by step in the LQG loop
// against the closed form V diag(lambda^k) V^-1 e_0 (F's eigendecomposition),
// and its decay against the estimator's slowest pole, |e_k| <= cond(V)
// rho^k |e_0|.
TEST(Kalman, TheEstimateConvergesAtTheEstimatorsPoles) {
  const Problem p = Problems().front();
  const KalmanDesign k = DiscreteKalman(p.Ad, p.Bd, p.C, p.W, p.V, p.ts);
  const MatrixXd I = MatrixXd::Identity(6, 6);
  const MatrixXd F = p.Ad * (I - k.L * p.C);
  const Eigen::EigenSolver<MatrixXd> eig(F);
  const Eigen::MatrixXcd Vec = eig.eigenvectors();
  const Eigen::VectorXcd lambda = eig.eigenvalues();
  const Eigen::MatrixXcd Vinv = Vec.inverse();
  double rho = 0.0;
  for (const Pole& q : k.estimator_poles) rho = std::max(rho, std::abs(q.value));
  const Eigen::JacobiSVD<Eigen::MatrixXcd> svd(Vec);
  const double cond = svd.singularValues()(0) / svd.singularValues()(5);
  Eigen::VectorXd x(6), xp = Eigen::VectorXd::Zero(6);
  x << 0.01, 0.05, -0.03, 0.0, 0.2, -0.1;  // the filter starts at 0: e_0 = x_0
  const Eigen::VectorXd e0 = x - xp;
  for (int step = 0; step <= 2000; ++step) {
    const Eigen::VectorXd e = x - xp;
    const Eigen::VectorXcd closed =
        Vec * (lambda.array().pow(static_cast<double>(step)).matrix().asDiagonal() * (Vinv * e0));
    // round-off of the recursion and of the decomposition, relative to e_0
    EXPECT_LT((e - closed.real()).norm(), 1e-9 * e0.norm()) << "step " << step;
    EXPECT_LT(closed.imag().norm(), 1e-9 * e0.norm());
    EXPECT_LE(e.norm(), cond * std::pow(rho, step) * e0.norm() * (1 + 1e-9) + 1e-15);
    // one period: the update with the noiseless reading, the command (eq 31
    // on the estimate, so that the unstable plant stays near upright and
    // the round-off near that of e_0), the prediction
    const Eigen::VectorXd xf = xp + k.L * (p.C * x - p.C * xp);
    const double u = -(paper::Eq31Gain() * xf)(0, 0);
    xp = p.Ad * xf + p.Bd * u;
    x = p.Ad * x + p.Bd * u;
  }
  EXPECT_LT((x - xp).norm(), 1e-6 * e0.norm()) << "converged after 2 s";
}

TEST(Kalman, RefusesWhatIsNoFilter) {
  const Problem p = Problems().front();
  MatrixXd W = p.W;
  W(0, 1) = 1.0;
  EXPECT_THROW(DiscreteKalman(p.Ad, p.Bd, p.C, W, p.V, p.ts), InputError);  // not symmetric
  EXPECT_THROW(DiscreteKalman(p.Ad, p.Bd, p.C, p.W, MatrixXd::Zero(3, 3), p.ts), InputError);
  EXPECT_THROW(DiscreteKalman(p.Ad, p.Bd, p.C, p.W, p.V, 0.0), InputError);
  EXPECT_THROW(DiscreteKalman(p.Ad, p.Bd, MatrixXd::Zero(3, 5), p.W, p.V, p.ts), InputError);
  // no measurement of the unstable modes: not detectable, no stabilising P
  EXPECT_THROW(DiscreteKalman(p.Ad, p.Bd, MatrixXd::Zero(3, 6), p.W, p.V, p.ts), InputError);
}

TEST(Kalman, CommandGivesTheDesignAndRefusesBadInput) {
  const auto r = cpdip::testing::RunCli("kalman --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  for (const char* key :
       {"Ad", "Bd", "C", "W", "V", "L", "P", "estimator_poles", "closed_loop_poles", "margins"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["estimator_poles"].size(), 6u);
  EXPECT_EQ(j["closed_loop_poles"].size(), 12u);
  EXPECT_TRUE(j["estimator_poles"][0].contains("re") && j["estimator_poles"][0].contains("im"));
  const Problem p = Problems().front();
  const KalmanDesign k = DiscreteKalman(p.Ad, p.Bd, p.C, p.W, p.V, p.ts);
  EXPECT_LT((FromRows(j["L"]) - k.L).norm(), 1e-12 * k.L.norm()) << "the library's own design";
  const struct {
    std::string args, says;
  } bad[] = {{"kalman --ts 0", "--ts"},
             {"kalman --ts 2", "--ts"},
             {"kalman --process-noise 1,2,3", "--process-noise"},
             {"kalman --process-noise 1,1,1,1,1,-1", "--process-noise"},
             {"kalman --measurement-noise 1e-6,0,1e-6", "--measurement-noise"},
             {"kalman --measurement-noise 1e-6,nan,1e-6", "--measurement-noise"},
             {"kalman --gain 1,2", "--gain"}};
  for (const auto& b : bad) {
    const auto e = cpdip::testing::RunCli(b.args);
    EXPECT_EQ(e.code, 2) << b.args;
    EXPECT_NE(e.err.find(b.says), std::string::npos) << b.args << ": " << e.err;
  }
}

}  // namespace
}  // namespace cpdip
