// The equivalent circuits: Table 2 to its printed digits, eqs 22-23 against
// the circuit laws, the exact circuit against the mechanical linearisation,
// and both netlists through ngspice against the project's own linear response.

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "cpdip/core/error.hpp"
#include "cpdip/model/circuit.hpp"
#include "cpdip/numerics/linear_response.hpp"

namespace cpdip {
namespace {

// rounds to `decimals` places, as a table prints
double Round(double v, int decimals) {
  const double s = std::pow(10.0, decimals);
  return std::round(v * s) / s;
}

TEST(PaperCircuit, ReproducesTable2ToTheDigitsPrinted) {
  const Circuit c = PaperCircuit(DefaultRig());
  const auto v = [&](const char* name) { return c.element(name).value.value(); };
  EXPECT_EQ(Round(v("L1"), 3), 1.095);
  EXPECT_EQ(Round(v("L2"), 4), 0.0025);
  EXPECT_EQ(Round(v("L3"), 4), 0.0027);
  EXPECT_EQ(v("C1"), 1e9);
  EXPECT_EQ(Round(v("C2"), 4), 6.6388);
  EXPECT_EQ(Round(v("C3"), 4), 5.6651);
  EXPECT_EQ(v("R1"), 0.001);
  EXPECT_EQ(v("R2"), 0.000565);
  EXPECT_EQ(v("R3"), 0.000072);
  EXPECT_EQ(v("m12"), 0.0514);
  EXPECT_EQ(v("m13"), 0.0);
  EXPECT_EQ(v("m23"), 0.0026);
}

// eqs 19-21 read as a mesh law: L di/dt = -diag(1/C1, 1/C2, -1/C3) q - R i - e1 E
TEST(PaperCircuit, Eqs22And23FollowFromTheCircuitLaws) {
  const Rig rig = DefaultRig();
  const Circuit c = PaperCircuit(rig);
  const auto v = [&](const char* name) { return c.element(name).value.value(); };
  Matrix3 l;
  l << v("L1"), v("m12"), v("m13"), v("m12"), v("L2"), v("m23"), v("m13"), v("m23"), v("L3");
  const Matrix3 l_inv = l.inverse();
  Matrix6 a = Matrix6::Zero();
  a.topRightCorner<3, 3>().setIdentity();
  a.bottomLeftCorner<3, 3>() =
      -l_inv * Vector3(1 / v("C1"), 1 / v("C2"), -1 / v("C3")).asDiagonal();
  a.bottomRightCorner<3, 3>() = -l_inv * Vector3(v("R1"), v("R2"), v("R3")).asDiagonal();
  Vector6 b = Vector6::Zero();
  b.tail<3>() = -l_inv.col(0);
  // the printed formulas with Z against an LU inverse: round-off relative to
  // the entries (up to ~60), amplified by cond(L) ~ 1e3
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 6; ++j) {
      EXPECT_NEAR(c.A(i, j), a(i, j), 1e-11 * (1 + std::abs(a(i, j)))) << i << "," << j;
    }
    EXPECT_NEAR(c.B[i], b[i], 1e-11 * (1 + std::abs(b[i]))) << i;
  }
}

TEST(PaperCircuit, WarnsThatItIsNotPassive) {
  const Circuit c = PaperCircuit(DefaultRig());
  std::string all;
  for (const std::string& w : c.warnings) all += w + "\n";
  // erratum 8: det L < 0, k23 = 0.0026 / sqrt(m1 l1^2 m2 l2^2) > 1
  EXPECT_NE(all.find("not positive definite"), std::string::npos) << all;
  EXPECT_NE(all.find("k23"), std::string::npos) << all;
  EXPECT_EQ(all.find("k12"), std::string::npos) << all;  // k12 = 0.98 is still < 1
}

Matrix6 Similar(const Circuit& c) { return c.to_mechanical * c.A * c.to_mechanical.inverse(); }

TEST(ExactCircuit, EqualsTheMechanicalLinearisation) {
  for (FrictionModel fm : {FrictionModel::kPhysical, FrictionModel::kPaper}) {
    Rig rig = DefaultRig();
    rig.friction_model = fm;
    rig.link1.inertia_kg_m2 = 8.2e-4;  // inertias change L2, L3: exercise them
    rig.link2.inertia_kg_m2 = 9.0e-4;
    const EulerLagrangeModel model(rig);
    for (Equilibrium eq : kAllEquilibria) {
      const Circuit c = ExactCircuit(model, eq);
      const Linearization lin = model.Linearize(eq);
      const Matrix6 a = Similar(c);
      const Vector6 b = c.to_mechanical * c.B;
      // two 3x3 inversions of well-conditioned matrices and a similarity by an
      // integer matrix: round-off relative to the largest entry (~600)
      const double scale = lin.A.cwiseAbs().maxCoeff();
      EXPECT_LT((a - lin.A).cwiseAbs().maxCoeff(), 1e-13 * scale) << ToString(eq);
      EXPECT_LT((b - lin.B).cwiseAbs().maxCoeff(), 1e-13 * scale) << ToString(eq);
    }
  }
}

TEST(ExactCircuit, ElementsInClosedForm) {
  const Rig rig = DefaultRig();
  const EulerLagrangeModel model(rig);
  const double g = rig.gravity_m_per_s2, m1 = rig.link1.mass_kg, m2 = rig.link2.mass_kg;
  const double l1 = rig.link1.com_m, l2 = rig.link2.com_m, lp1 = rig.link1.length_m;
  const double k1 = g * (m1 * l1 + m2 * lp1), k2 = g * m2 * l2;
  const Circuit up = ExactCircuit(model, Equilibrium::kUpright);
  const Circuit down = ExactCircuit(model, Equilibrium::kDown);
  const auto v = [](const Circuit& c, const char* n) { return c.element(n).value.value(); };
  // upright: negative capacitors -1/K; hanging: +1/K (relative round-off of a
  // 3x3 similarity)
  EXPECT_NEAR(v(up, "C2"), -1 / k1, 1e-14 / k1);
  EXPECT_NEAR(v(up, "C3"), -1 / k2, 1e-14 / k2);
  EXPECT_NEAR(v(down, "C2"), 1 / k1, 1e-14 / k1);
  EXPECT_NEAR(v(down, "C3"), 1 / k2, 1e-14 / k2);
  EXPECT_FALSE(up.element("C1").value.has_value());  // infinite: no capacitor
  EXPECT_NEAR(v(up, "L1"), rig.cart.mass_kg + m1 + m2, 1e-15);
  EXPECT_NEAR(v(up, "L2"), m1 * l1 * l1 + m2 * lp1 * lp1, 1e-16);
  EXPECT_NEAR(v(up, "L3"), m2 * l2 * l2, 1e-17);
  EXPECT_NEAR(v(up, "m12"), -(m1 * l1 + m2 * lp1), 1e-16);
  EXPECT_NEAR(v(up, "m13"), -m2 * l2, 1e-16);
  EXPECT_NEAR(v(up, "m23"), m2 * lp1 * l2, 1e-17);
  // physical friction: b1 alone in mesh 2, b2 shared by meshes 2 and 3
  EXPECT_NEAR(v(up, "R2"), rig.link1.friction_n_m_s_per_rad, 1e-18);
  EXPECT_NEAR(v(up, "R3"), rig.link2.friction_n_m_s_per_rad, 1e-18);
  EXPECT_NEAR(v(up, "R4"), 0.0, 1e-18);
}

TEST(ExactCircuit, HangingIsPassiveUprightIsNot) {
  const EulerLagrangeModel model(DefaultRig());
  const Circuit down = ExactCircuit(model, Equilibrium::kDown);
  EXPECT_TRUE(down.warnings.empty()) << down.warnings.front();
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Matrix3>(down.inductance).eigenvalues().minCoeff(), 0);
  const Circuit up = ExactCircuit(model, Equilibrium::kUpright);
  EXPECT_EQ(up.warnings.size(), 2u);  // C2 and C3 negative
}

// ---- ngspice -------------------------------------------------------------

struct Transient {
  std::vector<double> t;
  std::vector<Vector6> x;  // [q1, q2, q3, i1, i2, i3]
};

// runs `ngspice -b` on the netlist of `c` from x0 and reads its wrdata table
Transient RunNgspice(const Circuit& c, const Vector6& x0, const SpiceTransient& tran_in,
                     const std::string& tag) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("cpdip_spice_" + tag + "_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  SpiceTransient tran = tran_in;
  tran.output_file = (dir / "out.txt").string();
  const auto cir = dir / "circuit.cir";
  std::ofstream(cir) << SpiceNetlist(c, x0, tran);
  // bounded: a netlist ngspice cannot finish (issue 16's hanging circuit ran
  // on for minutes) fails here within 60 s
  const std::string cmd =
      "timeout 60 ngspice -b " + cir.string() + " > " + (dir / "log.txt").string() + " 2>&1";
  const int status = std::system(cmd.c_str());
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0)
      << "ngspice failed (is the Debian package ngspice installed?): " << cmd;
  Transient out;
  std::ifstream in(tran.output_file);
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    double col[12];
    int n = 0;
    while (n < 12 && s >> col[n]) ++n;
    if (n < 12) continue;
    out.t.push_back(col[0]);
    Vector6 x;
    for (int k = 0; k < 6; ++k) x[k] = col[2 * k + 1];
    out.x.push_back(x);
  }
  std::filesystem::remove_all(dir);
  return out;
}

// the largest deviation between ngspice and exp(A t) x0 + ..., per signal,
// relative to that signal's largest magnitude over the run: {charges, currents}
std::array<double, 2> CompareWithLinearResponse(const Circuit& c, const Vector6& x0,
                                                const SpiceTransient& tran,
                                                const std::string& tag) {
  const Transient sp = RunNgspice(c, x0, tran, tag);
  const int steps = static_cast<int>(std::lround(tran.t_stop_s / tran.t_step_s));
  EXPECT_GE(static_cast<int>(sp.t.size()), steps) << tag;
  if (sp.t.empty()) return {INFINITY, INFINITY};
  const auto ref = LinearResponse(c.A, c.B, x0, Eigen::VectorXd::Constant(1, tran.source_e),
                                  tran.t_step_s, steps);
  std::array<double, 2> worst = {0.0, 0.0};
  for (int k = 0; k < 6; ++k) {
    double peak = 0.0, err = 0.0;
    for (std::size_t n = 0; n < sp.t.size() && n < ref.size(); ++n) {
      EXPECT_NEAR(sp.t[n], n * tran.t_step_s, 1e-12);
      peak = std::max(peak, std::abs(ref[n][k]));
      err = std::max(err, std::abs(sp.x[n][k] - ref[n][k]));
    }
    if (peak > 1e-12) worst[k < 3 ? 0 : 1] = std::max(worst[k < 3 ? 0 : 1], err / peak);
  }
  return worst;
}

// ngspice's trapezoidal rule at reltol 1e-8 with internal steps <= 10 us:
// its local-error control acts on charges and fluxes, which follow the exact
// solution to ~1e-7 of their peak here (1e-5 is the bound); the currents are
// differences of those and carry ~1e-5 (1e-3 is the bound). A wrong element,
// sign or coupling in the netlist shows as an O(1) difference.
void ExpectAgreement(const std::array<double, 2>& err) {
  EXPECT_LT(err[0], 1e-5) << "charges";
  EXPECT_LT(err[1], 1e-3) << "currents";
}

TEST(Spice, PassiveHangingCircuitMatchesOwnLinearResponse) {
  const Circuit c = ExactCircuit(EulerLagrangeModel(DefaultRig()), Equilibrium::kDown);
  Vector6 x0;
  x0 << 0.0, 0.05, -0.03, 0.0, 0.0, 0.2;  // circuit state: charges and currents
  SpiceTransient tran;
  tran.t_stop_s = 1.0;  // four periods of the slow 5.3 rad/s mode
  tran.t_step_s = 1e-3;
  tran.source_e = 0.1;
  ExpectAgreement(CompareWithLinearResponse(c, x0, tran, "down"));
}

TEST(Spice, UprightCircuitWithNegativeCapacitorsMatchesOwnLinearResponse) {
  const Circuit c = ExactCircuit(EulerLagrangeModel(DefaultRig()), Equilibrium::kUpright);
  Vector6 x0;
  x0 << 0.0, 0.01, -0.01, 0.0, 0.0, 0.0;
  SpiceTransient tran;
  tran.t_stop_s = 0.3;  // e^(24.3 * 0.3) = 1500-fold growth of the unstable mode
  tran.t_step_s = 1e-3;
  ExpectAgreement(CompareWithLinearResponse(c, x0, tran, "up"));
}

TEST(Spice, PaperCircuitRunsAsPrinted) {
  // ngspice accepts the paper's k23 > 1 (it only needs a non-singular L): its
  // transient must then follow eqs 22-23
  const Circuit c = PaperCircuit(DefaultRig());
  Vector6 x0;
  x0 << 0.0, 0.01, -0.01, 0.0, 0.0, 0.0;
  SpiceTransient tran;
  tran.t_stop_s = 0.5;
  tran.t_step_s = 1e-3;
  ExpectAgreement(CompareWithLinearResponse(c, x0, tran, "paper"));
}

// every netlist, from many states: the four equilibria's exact circuits and
// the paper's, from each unit direction of the state and two seeded random
// states, without and with a source; each run bounded in time and checked
// against the linear response
TEST(Spice, EveryCircuitFromManyStatesRunsAndFollowsItsLinearResponse) {
  const EulerLagrangeModel model(DefaultRig());
  std::vector<std::pair<std::string, Circuit>> circuits;
  for (Equilibrium eq : kAllEquilibria) {
    circuits.emplace_back(std::string(ToString(eq)), ExactCircuit(model, eq));
  }
  circuits.emplace_back("paper", PaperCircuit(DefaultRig()));
  std::mt19937_64 rng(16);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const Vector6 scale = (Vector6() << 0.02, 0.02, 0.02, 0.1, 0.1, 0.1).finished();
  std::vector<std::pair<Vector6, double>> starts;  // x0 and the source
  for (int k = 0; k < 6; ++k) starts.emplace_back(Vector6::Unit(k).cwiseProduct(scale), 0.0);
  for (int r = 0; r < 2; ++r) {
    Vector6 x;
    for (int k = 0; k < 6; ++k) x[k] = unit(rng) * scale[k];
    starts.emplace_back(x, 0.0);
    starts.emplace_back(x, 0.5);
  }
  starts.emplace_back(Vector6::Zero(), 0.5);  // the source alone
  for (const auto& [name, c] : circuits) {
    for (std::size_t i = 0; i < starts.size(); ++i) {
      SpiceTransient tran;
      tran.t_stop_s = 0.2;  // upright: e^(24.3 * 0.2) = 130-fold growth at most
      tran.t_step_s = 1e-3;
      tran.source_e = starts[i].second;
      const std::string tag = fmt::format("{}_{}", name, i);
      SCOPED_TRACE(tag);
      ExpectAgreement(CompareWithLinearResponse(c, starts[i].first, tran, tag));
    }
  }
}

TEST(Spice, RefusesWhatNoSpiceElementRepresents) {
  Circuit c = ExactCircuit(EulerLagrangeModel(DefaultRig()), Equilibrium::kDown);
  c.inductance(2, 2) = -1.0;
  EXPECT_THROW(SpiceNetlist(c, Vector6::Zero(), {}), InputError);
  SpiceTransient bad;
  bad.t_step_s = 0.0;
  EXPECT_THROW(SpiceNetlist(ExactCircuit(EulerLagrangeModel(DefaultRig()), Equilibrium::kDown),
                            Vector6::Zero(), bad),
               InputError);
}

}  // namespace
}  // namespace cpdip
