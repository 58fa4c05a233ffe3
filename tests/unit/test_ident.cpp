// Identification from free swings (eq 24) against independent checks: the
// exact pendulum period (complete elliptic integral), a second integrator and
// form, recovery of known parameters through quantisation and noise, interval
// coverage over seeded trials, the EL model's mass matrix for the rig mapping,
// and every refusal of a bad record.

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "cpdip/core/error.hpp"
#include "cpdip/ident/pendulum_fit.hpp"
#include "cpdip/ident/rig_update.hpp"
#include "cpdip/io/swing_file.hpp"
#include "cpdip/model/euler_lagrange.hpp"
#include "test_support.hpp"

namespace cpdip {
namespace {

using testing::kPi;

// the paper's experiment on the built-in rig, as the rig would record it
// (PaperSwingSynthesis: its encoder, Fig 7's link noise, a release 13 ms
// before the first sample); the truth is the paper's J and b
SwingSynthesis PaperSwing(SwingExperiment e, std::uint64_t seed) {
  return PaperSwingSynthesis(DefaultRig(), e, seed);
}

PendulumFitOptions OptionsFor(const SwingSynthesis& s) {
  PendulumFitOptions o;
  o.mass_kg = s.mass_kg;
  o.com_m = s.com_m;
  o.gravity_m_per_s2 = s.gravity_m_per_s2;
  return o;
}

TEST(SwingSimulation, UndampedPeriodIsTheEllipticClosedForm) {
  // released at rest from 90 deg: T = 4 K(sin 45 deg) / w_n. With h = T / (4 N)
  // the quarter, half and full periods fall on samples N, 2N, 4N exactly.
  const double k = 50.0, T = 4.0 * std::comp_ellint_1(std::sin(kPi / 4)) / std::sqrt(k);
  const std::size_t N = 500;
  const std::vector<double> th = SimulateSwing(k, 0.0, kPi / 2, 0.0, T / (4 * N), 4 * N + 1, 1);
  // RK4's global error over one period at w h ~ 4e-3 is ~1e-11 rad: 1e-9 bounds it
  EXPECT_NEAR(th[N], 0.0, 1e-9);
  EXPECT_NEAR(th[2 * N], -kPi / 2, 1e-9);
  EXPECT_NEAR(th[4 * N], kPi / 2, 1e-9);
}

TEST(SwingSimulation, EqualsDormandPrinceOnTheAngleForm) {
  // the fit's RK4 on (sin, cos, rate) against the synthesis's DP5(4) on
  // (theta, rate) at rtol 1e-12, damped, 20 s
  SwingSynthesis s;
  s.J = 0.003;
  s.b = 0.001;
  s.mass_kg = 0.12;
  s.com_m = 0.15;
  s.release_rad = 1.2;
  const SwingRecord rec = SynthesizeSwing(s);
  const double k = s.mass_kg * s.gravity_m_per_s2 * s.com_m / s.J;
  const std::vector<double> th =
      SimulateSwing(k, s.b / s.J, s.release_rad, 0.0, rec.period_s, rec.theta_rad.size(), 1);
  double worst = 0.0;
  for (std::size_t i = 0; i < th.size(); ++i) {
    worst = std::max(worst, std::abs(th[i] - rec.theta_rad[i]));
  }
  // both integrators' global errors over 20 s (w h = 7.7e-3) are ~1e-9 rad or below
  EXPECT_LT(worst, 1e-8);
}

TEST(SwingFit, RecoversThePaperValuesThroughQuantisationAndNoise) {
  for (SwingExperiment e : {SwingExperiment::kElbowLocked, SwingExperiment::kBottomLocked}) {
    for (std::uint64_t seed : {1u, 2u, 3u}) {
      const SwingSynthesis s = PaperSwing(e, seed);
      const PendulumFit f = FitPendulum(SynthesizeSwing(s), OptionsFor(s));
      // the bounds: J within 1 %, b within 5 %
      EXPECT_LT(std::abs(f.J / s.J - 1.0), 0.01) << SwingExperimentName(e) << " seed " << seed;
      EXPECT_LT(std::abs(f.b / s.b - 1.0), 0.05) << SwingExperimentName(e) << " seed " << seed;
      EXPECT_TRUE(f.converged);
      // the residual is the noise and the count: sqrt(1e-5 + res^2 / 12) and a bit
      const double res = 2.0 * kPi / static_cast<double>(s.counts_per_rev);
      EXPECT_LT(f.rms_residual_rad, 1.2 * std::sqrt(1e-5 + res * res / 12.0 + res * res / 4.0));
      // the frequency-based first guess is already within 2 % (exact period formula)
      const double wn = std::sqrt(s.mass_kg * s.gravity_m_per_s2 * s.com_m / s.J);
      EXPECT_LT(std::abs(f.guess_frequency_rad_s / wn - 1.0), 0.02);
    }
  }
}

TEST(SwingFit, TrueValuesLieInsideTheIntervalsInMostSeededTrials) {
  // 20 seeds per experiment; a 95 % interval should hold the truth ~19 times.
  // Quantisation is not white noise, so demand "most": at least 15 of 20.
  for (SwingExperiment e : {SwingExperiment::kElbowLocked, SwingExperiment::kBottomLocked}) {
    int j_in = 0, b_in = 0;
    const int trials = 20;
    for (int seed = 100; seed < 100 + trials; ++seed) {
      const SwingSynthesis s = PaperSwing(e, static_cast<std::uint64_t>(seed));
      const PendulumFit f = FitPendulum(SynthesizeSwing(s), OptionsFor(s));
      j_in += (f.J_ci[0] <= s.J && s.J <= f.J_ci[1]) ? 1 : 0;
      b_in += (f.b_ci[0] <= s.b && s.b <= f.b_ci[1]) ? 1 : 0;
    }
    const std::string name(SwingExperimentName(e));
    RecordProperty(name + "_J_inside", j_in);
    RecordProperty(name + "_b_inside", b_in);
    std::printf("%s: J inside %d/%d, b inside %d/%d\n", name.c_str(), j_in, trials, b_in, trials);
    EXPECT_GE(j_in, 15) << name;
    EXPECT_GE(b_in, 15) << name;
  }
}

TEST(SwingFit, RecoversAKnownAngleOffsetWithoutBiasingB) {
  // an encoder zeroed 10 mrad off hanging: the offset is fitted, inside its
  // interval, and b stays within its interval of the truth (without the
  // offset parameter 2 mrad already moved b beyond it; docs/identification.md)
  SwingSynthesis s = PaperSwing(SwingExperiment::kBottomLocked, 7);
  s.counts_per_rev = 0;  // no floor bias: the offset is exactly the one added
  SwingRecord rec = SynthesizeSwing(s);
  for (double& th : rec.theta_rad) th += 0.01;
  const PendulumFit f = FitPendulum(rec, OptionsFor(s));
  EXPECT_LE(f.offset_ci[0], 0.01);
  EXPECT_GE(f.offset_ci[1], 0.01);
  EXPECT_NEAR(f.offset_rad, 0.01, 1e-4);  // ~3e-3 rad noise over 20001 samples
  EXPECT_LE(f.b_ci[0], s.b);
  EXPECT_GE(f.b_ci[1], s.b);
  // the fitted model's reading leaves the noise as the residual
  const std::vector<double> model = FittedSwing(f, rec, OptionsFor(s));
  double sse = 0.0;
  for (std::size_t i = 0; i < model.size(); ++i) {
    sse += (rec.theta_rad[i] - model[i]) * (rec.theta_rad[i] - model[i]);
  }
  // sample std of 20001 Gaussian draws: within 3 % of sqrt(1e-5) (a 3-sigma
  // bound is 1.5 %)
  EXPECT_NEAR(std::sqrt(sse / static_cast<double>(model.size())), std::sqrt(1e-5),
              0.03 * std::sqrt(1e-5));
}

TEST(SwingFit, FindsTheMinimumFromAPoorRecordStart) {
  // released at 60 deg, record from 0.4 s after release (mid-swing, fast),
  // a 100 Hz logger, no encoder: the first guess must still lead home
  SwingSynthesis s;
  s.J = 0.01;
  s.b = 0.002;
  s.mass_kg = 0.2;
  s.com_m = 0.2;
  s.release_rad = kPi / 3;
  s.record_delay_s = 0.4;
  s.rate_hz = 100.0;
  s.duration_s = 15.0;
  s.noise_std_rad = 1e-3;
  const PendulumFit f = FitPendulum(SynthesizeSwing(s), OptionsFor(s));
  EXPECT_LT(std::abs(f.J / s.J - 1.0), 0.01);
  EXPECT_LT(std::abs(f.b / s.b - 1.0), 0.05);
}

// ---------------------------------------------------------------------------
// the rig mapping against the Euler-Lagrange model

Rig RigWithInertias() {
  Rig rig = DefaultRig();
  rig.link1.inertia_kg_m2 = 8.2e-4;
  rig.link2.inertia_kg_m2 = 9.0e-4;
  rig.link1.friction_n_m_s_per_rad = 0.002;
  rig.link2.friction_n_m_s_per_rad = 0.0007;
  return rig;
}

TEST(RigMapping, LockedGeometryIsTheModelsMassMatrixAndPotential) {
  const Rig rig = RigWithInertias();
  const EulerLagrangeModel el(rig);
  const double g = rig.gravity_m_per_s2;
  // elbow locked straight (th2 = 0): J = M11, and V(th1 = 0) - V(th1 = pi) = 2 g m lc
  const LockedPendulum e = LockedGeometry(rig, SwingExperiment::kElbowLocked);
  const double J1 = el.MassMatrix(Vector3(0.0, 0.7, 0.0))(1, 1);
  EXPECT_NEAR(e.known_J_kg_m2 + rig.link1.inertia_kg_m2, J1, 1e-15);
  const double mlc1 =
      (el.PotentialEnergy(Vector3(0, 0, 0)) - el.PotentialEnergy(Vector3(0, kPi, 0))) / (2 * g);
  EXPECT_NEAR(e.mass_kg * e.com_m, mlc1, 1e-15);
  EXPECT_DOUBLE_EQ(e.mass_kg, rig.link1.mass_kg + rig.link2.mass_kg);
  // bottom locked: J = M22, and the top link's potential swing
  const LockedPendulum b = LockedGeometry(rig, SwingExperiment::kBottomLocked);
  const double J2 = el.MassMatrix(Vector3(0.0, 0.3, 1.1))(2, 2);
  EXPECT_NEAR(b.known_J_kg_m2 + rig.link2.inertia_kg_m2, J2, 1e-15);
  const double mlc2 =
      (el.PotentialEnergy(Vector3(0, 0.3, -0.3)) - el.PotentialEnergy(Vector3(0, 0.3, kPi - 0.3))) /
      (2 * g);
  EXPECT_NEAR(b.mass_kg * b.com_m, mlc2, 1e-15);
}

// a fit with exactly these values (intervals of zero width)
PendulumFit Exact(double J, double b) {
  PendulumFit f;
  f.J = J;
  f.b = b;
  f.J_ci = {J, J};
  f.b_ci = {b, b};
  return f;
}

// What each locked swing would measure is read off the EL model of the true
// rig: J from its mass matrix (M11 at th2 = 0, M22), b from its damping matrix
// (D11 with th2d = 0, D22 with th1d = 0), for both friction models.
TEST(RigMapping, BothSwingsRoundTripToTheRigsInertiasAndFrictions) {
  for (FrictionModel fm : {FrictionModel::kPhysical, FrictionModel::kPaper}) {
    Rig truth = RigWithInertias();
    truth.friction_model = fm;
    const EulerLagrangeModel el(truth);
    const Matrix3 M = el.MassMatrix(Vector3(0, 0, 0)), D = el.DampingMatrix();
    Rig rig = DefaultRig();  // point masses, the paper's frictions
    rig.friction_model = fm;
    rig = ApplySwingFit(rig, SwingExperiment::kBottomLocked, Exact(M(2, 2), D(2, 2))).rig;
    const RigUpdate u = ApplySwingFit(rig, SwingExperiment::kElbowLocked, Exact(M(1, 1), D(1, 1)));
    rig = u.rig;
    EXPECT_NEAR(rig.link1.inertia_kg_m2, truth.link1.inertia_kg_m2, 1e-15);
    EXPECT_NEAR(rig.link2.inertia_kg_m2, truth.link2.inertia_kg_m2, 1e-15);
    EXPECT_NEAR(rig.link1.friction_n_m_s_per_rad, truth.link1.friction_n_m_s_per_rad, 1e-18);
    EXPECT_EQ(rig.link2.friction_n_m_s_per_rad, truth.link2.friction_n_m_s_per_rad);
    EXPECT_NE(u.note.find("used the rig's link2.inertia"), std::string::npos) << u.note;
  }
  // eq 5's b1 + b2 below the rig's b2: refused
  Rig paper = DefaultRig();
  paper.friction_model = FrictionModel::kPaper;
  const double J1 = LockedGeometry(paper, SwingExperiment::kElbowLocked).known_J_kg_m2 * 1.1;
  EXPECT_THROW(ApplySwingFit(paper, SwingExperiment::kElbowLocked,
                             Exact(J1, 0.5 * paper.link2.friction_n_m_s_per_rad)),
               InputError);
}

TEST(RigMapping, PaperJ1OnTheDefaultGeometryIsRefusedWithTheLengthThatFits) {
  const Rig rig = DefaultRig();
  const double J1 = PaperSwingFit(SwingExperiment::kElbowLocked).J;
  try {
    PendulumFit f = Exact(J1, 0.000565);
    f.J_ci = {J1 * 0.999, J1 * 1.001};
    ApplySwingFit(rig, SwingExperiment::kElbowLocked, f);
    FAIL() << "expected a refusal";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("link1.inertia would be"), std::string::npos) << m;
    EXPECT_NE(m.find("link1.length = "), std::string::npos) << m;
    // the length it names really makes I1 = 0 at the swing's J / (m lc)
    const auto at = m.find("link1.length = ") + 15;
    Rig fixed = rig;
    fixed.link1.length_m = std::stod(m.substr(at));
    const LockedPendulum p0 = LockedGeometry(rig, SwingExperiment::kElbowLocked);
    const LockedPendulum p1 = LockedGeometry(fixed, SwingExperiment::kElbowLocked);
    const double ratio = J1 / (p0.mass_kg * p0.com_m);
    // printed to 5 decimals (5e-6 m), which moves J / (m lc) by < 1e-5 relative
    EXPECT_NEAR(p1.known_J_kg_m2 / (p1.mass_kg * p1.com_m), ratio, 1e-4 * ratio);
  }
  // within its interval a slightly negative I is clamped to 0, with a note
  const LockedPendulum p = LockedGeometry(rig, SwingExperiment::kBottomLocked);
  PendulumFit low = Exact(p.known_J_kg_m2 * 0.9999, 7.2e-5);
  low.J_ci = {p.known_J_kg_m2 * 0.999, p.known_J_kg_m2 * 1.001};
  const RigUpdate u = ApplySwingFit(rig, SwingExperiment::kBottomLocked, low);
  EXPECT_EQ(u.inertia_kg_m2, 0.0);
  EXPECT_FALSE(u.note.empty());
}

// ---------------------------------------------------------------------------
// records: parsing and every refusal

std::string GoodCsv(std::size_t n = 3000, double h = 0.001) {
  std::string s = "t,theta\n";
  const double w = 7.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) * h;
    s += std::to_string(t) + "," + std::to_string(1.2 * std::cos(w * t)) + "\n";
  }
  return s;
}

void ExpectRefused(const std::string& csv, const std::string& needle,
                   const SwingCsvOptions& o = {}) {
  try {
    ParseSwingCsv(csv, "swing.csv", o);
    FAIL() << "expected a refusal containing: " << needle;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(SwingCsv, ReadsColumnsInAnyOrderAndEveryUnit) {
  const SwingRecord r = ParseSwingCsv(GoodCsv(), "swing.csv");
  EXPECT_EQ(r.theta_rad.size(), 3000u);
  EXPECT_NEAR(r.period_s, 0.001, 1e-9);
  EXPECT_NEAR(r.theta_rad[0], 1.2, 1e-6);
  const SwingRecord swapped = ParseSwingCsv(
      "# comment\nextra, theta ,t\n" +
          [] {
            std::string s;
            for (int i = 0; i < 3000; ++i) {
              s += "9," + std::to_string(std::cos(7.0 * i * 0.001)) + "," +
                   std::to_string(i * 0.001) + "\n\n";
            }
            return s;
          }(),
      "swapped.csv");
  EXPECT_EQ(swapped.theta_rad.size(), 3000u);
  // counts and degrees round-trip through FormatSwingCsv
  SwingSynthesis s;
  s.J = 0.003;
  s.b = 1e-4;
  s.mass_kg = 0.12;
  s.com_m = 0.15;
  s.counts_per_rev = 12000;
  s.duration_s = 3.0;
  const SwingRecord rec = SynthesizeSwing(s);
  SwingCsvOptions counts;
  counts.unit = AngleUnit::kCounts;
  counts.counts_per_rev = 12000;
  const SwingRecord back =
      ParseSwingCsv(FormatSwingCsv(rec, AngleUnit::kCounts, 12000), "c", counts);
  SwingCsvOptions deg;
  deg.unit = AngleUnit::kDeg;
  const SwingRecord back_deg = ParseSwingCsv(FormatSwingCsv(rec, AngleUnit::kDeg), "d", deg);
  ASSERT_EQ(back.theta_rad.size(), rec.theta_rad.size());
  for (std::size_t i = 0; i < rec.theta_rad.size(); ++i) {
    // whole counts times 2 pi / 12000 again: equal to rounding (1e-15 rad)
    EXPECT_NEAR(back.theta_rad[i], rec.theta_rad[i], 1e-13);
    EXPECT_NEAR(back_deg.theta_rad[i], rec.theta_rad[i], 1e-13);
  }
}

TEST(SwingCsv, EveryBadRecordIsRefusedWithItsLine) {
  ExpectRefused("", "empty");
  ExpectRefused("time,angle\n0,1\n", "swing.csv:1: the header \"time,angle\" lacks the columns");
  ExpectRefused("t,angle\n0,1\n", "lacks the column 'theta'");
  ExpectRefused("theta\n1\n", "lacks the column 't'");
  ExpectRefused("t,theta\n0,1\n0.001,abc\n",
                "swing.csv:3: column 'theta': \"abc\" is not a number");
  ExpectRefused("t,theta\n0,1\n0.001,1.5x\n", "swing.csv:3: column 'theta'");
  ExpectRefused("t,theta\n0,1\n,1\n", "swing.csv:3: column 't'");
  ExpectRefused("t,theta\n0,nan\n", "swing.csv:2: column 'theta': nan is not a finite number");
  ExpectRefused("t,theta\n0,inf\n", "not a finite number");
  ExpectRefused("t,theta\n0,1e999\n", "not a finite number");
  ExpectRefused("t,x,theta\n0,1,2\n0.001,1\n",
                "swing.csv:3: 2 field(s), but t is column 1 and theta column 3 of the header");
  ExpectRefused("t,theta\n0,7\n", "swing.csv:2: theta = 7 is 7 rad from hanging");
  ExpectRefused("t,theta\n0,3\n0.001,-3\n", "swing.csv:3: theta jumps by -6");
  // clock drift: steps 0.9 % long for the first half, 0.9 % short after; each
  // step passes the 1 % test, the time stamps drift 4.5 periods off the grid
  {
    std::string drift = "t,theta\n";
    double t = 0.0;
    for (int i = 0; i < 1000; ++i) {
      drift += std::to_string(t) + "," + std::to_string(std::cos(7.0 * t)) + "\n";
      t += i < 500 ? 0.001009 : 0.000991;
    }
    ExpectRefused(drift, "sample periods off the uniform grid");
  }
  // whitespace, a byte-order mark and a '+' sign are fine
  EXPECT_EQ(ParseSwingCsv("\xEF\xBB\xBFt,theta\n" + GoodCsv().substr(8) + "3.0, +0.1\n", "bom")
                .theta_rad.back(),
            0.1);
  {
    SwingRecord big;
    big.period_s = 1e-3;
    big.source = "big";
    big.theta_rad.assign(kMaxSwingSamples + 1, 0.1);
    EXPECT_THROW(CheckSwingRecord(big), InputError);
    big.theta_rad.assign(100, 0.0);
    try {
      CheckSwingRecord(big);
      ADD_FAILURE() << "an all-zero record must be refused";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("never leaves hanging"), std::string::npos);
    }
    SwingRecord tiny = ParseSwingCsv(GoodCsv(), "tiny");
    tiny.period_s = 1e-300;
    EXPECT_THROW(CheckSwingRecord(tiny), InputError);
    // counts too large for the file are refused, not written as garbage
    tiny.period_s = 1e-3;
    EXPECT_THROW(FormatSwingCsv(tiny, AngleUnit::kCounts, std::int64_t{1} << 60), InputError);
  }
  try {
    LoadSwingCsv(std::filesystem::temp_directory_path());
    ADD_FAILURE() << "a directory must be refused";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("is a directory"), std::string::npos);
  }
  {
    SwingSynthesis bad;
    bad.J = 0.003;
    bad.mass_kg = 0.12;
    bad.com_m = 0.15;
    bad.noise_std_rad = 1e300;  // would overflow the variance
    EXPECT_THROW(SynthesizeSwing(bad), InputError);
    bad.noise_std_rad = 0.0;
    bad.rate_hz = 1e6;  // 2e7 samples: beyond kMaxSwingSamples
    EXPECT_THROW(SynthesizeSwing(bad), InputError);
  }
  ExpectRefused("t,theta\n0,1\n0.001,1\n0.001,1\n", "swing.csv:4: t = 0.001 s does not increase");
  ExpectRefused("t,theta\n0,1\n0.002,1\n0.001,1\n", "does not increase");
  // uneven: one step of 2 ms in a 1 ms record
  std::string uneven = GoodCsv(2000);
  uneven += "2.001,0.5\n";
  ExpectRefused(uneven, "swing.csv:2002: sampling step");
  ExpectRefused(GoodCsv(10), "10 sample(s); the fit needs at least 50");
  // long enough in samples, but not a full swing: 0.4 s of a 0.9 s period
  ExpectRefused(GoodCsv(400), "passes through hanging (theta = 0) 1 time(s)");
  // a swing about the wrong zero never passes 0
  SwingCsvOptions off;
  off.offset_rad = 2.0;
  ExpectRefused(GoodCsv(), "0 time(s)", off);
  SwingCsvOptions counts;
  counts.unit = AngleUnit::kCounts;
  ExpectRefused(GoodCsv(), "counts per revolution", counts);
  EXPECT_THROW(ParseAngleUnit("grad", "--units"), InputError);
  EXPECT_THROW(ParseSwingExperiment("locked", "--experiment"), InputError);
  EXPECT_THROW(LoadSwingCsv("/nonexistent/swing.csv"), InputError);
  // the fit's own options
  PendulumFitOptions bad;
  bad.mass_kg = -1.0;
  bad.com_m = 0.1;
  EXPECT_THROW(FitPendulum(ParseSwingCsv(GoodCsv(), "s"), bad), InputError);
}

TEST(SwingCsv, FitCsvIsTheRecordBesideTheModelAndReadsBack) {
  const SwingRecord r = ParseSwingCsv(GoodCsv(), "swing.csv");
  std::vector<double> model(r.theta_rad.size());
  for (std::size_t i = 0; i < model.size(); ++i) model[i] = 0.999 * r.theta_rad[i];
  const std::string csv = FormatFitCsv(r, model);
  EXPECT_TRUE(csv.starts_with("t,theta,theta_fit,residual\n"));
  // the t, theta columns read back as the record itself (17 digits: exact)
  const SwingRecord back = ParseSwingCsv(csv, "fit.csv");
  EXPECT_EQ(back.theta_rad, r.theta_rad);
  EXPECT_EQ(back.t0_s, r.t0_s);
  // the last line: theta_fit exact, the residual to its 7 printed digits
  const std::string last = csv.substr(csv.rfind('\n', csv.size() - 2) + 1);
  const std::size_t c2 = last.find(',', last.find(',') + 1), c3 = last.rfind(',');
  EXPECT_EQ(std::stod(last.substr(c2 + 1, c3 - c2 - 1)), model.back());
  const double residual = r.theta_rad.back() - model.back();
  EXPECT_NEAR(std::stod(last.substr(c3 + 1)), residual, 1e-6 * std::abs(residual));
  EXPECT_THROW(FormatFitCsv(r, std::vector<double>(3)), InputError);
  try {
    WriteFitCsv("/nonexistent/dir/fit.csv", r, model);
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "/nonexistent/dir/fit.csv: cannot write");
  }
}

}  // namespace
}  // namespace cpdip
