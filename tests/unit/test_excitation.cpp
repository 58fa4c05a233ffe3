// The identification's excitation (issue 39): its samples against their
// definitions and spectra, the command it adds, the scenario's [excitation],
// and the amplitude `cpdip excite` picks.

#include <gtest/gtest.h>

#include <unsupported/Eigen/FFT>

#include <unistd.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <complex>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>
#include <vector>

#include "cli_run.hpp"
#include "cpdip/control/controller.hpp"
#include "cpdip/control/excitation.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/io/scenario_file.hpp"
#include "cpdip/paper/presets.hpp"
#include "cpdip/sim/simulator.hpp"

namespace cpdip {
namespace {

// the share of a signal's energy (its DFT's, one side) within [f0, f1]
double InBand(const std::vector<double>& v, double ts, double f0, double f1) {
  Eigen::FFT<double> fft;
  std::vector<std::complex<double>> spectrum;
  fft.fwd(spectrum, v);
  const double df = 1.0 / (static_cast<double>(v.size()) * ts);
  double in = 0.0, all = 0.0;
  for (std::size_t i = 1; i <= v.size() / 2; ++i) {
    const double p = std::norm(spectrum[i]), f = static_cast<double>(i) * df;
    all += p;
    if (f >= f0 && f <= f1) in += p;
  }
  return in / all;
}

ExcitationSpec Spec(ExcitationKind kind) {
  ExcitationSpec s;
  s.kind = kind;
  s.amplitude_v = 2.0;
  s.f0_hz = 0.2;
  s.f1_hz = 5.0;
  s.start_s = 1.0;
  s.duration_s = 20.0;
  s.seed = 7;
  return s;
}

// The chirp is its formula, sample by sample; its energy lies in the band it
// sweeps but for the leakage at its two ends (a sweep of 4.6 octaves over
// 20 s: the ends' spread is of order sqrt(rate) = 0.4 Hz about f0 and 2 Hz
// about f1, a few per cent of the energy: 90% is a floor it clears).
TEST(Excitation, TheChirpIsItsSweepAndLiesInItsBand) {
  const ExcitationSpec s = Spec(ExcitationKind::kChirp);
  const auto e = MakeExcitation(s, 1e-3);
  ASSERT_EQ(e->v.size(), 20000u);
  EXPECT_EQ(e->start, 1000);
  const double rate = std::log(25.0) / 20.0;
  for (const std::size_t i : {0u, 1u, 777u, 12345u, 19999u}) {
    const double t = static_cast<double>(i) * 1e-3;
    const double want =
        2.0 * std::sin(2.0 * std::numbers::pi * 0.2 / rate * (std::exp(rate * t) - 1.0));
    EXPECT_NEAR(e->v[i], want, 1e-12) << i;  // (expm1 against exp - 1: rounding)
  }
  for (double v : e->v) ASSERT_LE(std::abs(v), 2.0);
  EXPECT_GT(InBand(e->v, 1e-3, 0.2, 5.0), 0.9);
  // added in periods start .. start + n - 1 only
  EXPECT_EQ(e->VoltageAt(999), 0.0);
  EXPECT_EQ(e->VoltageAt(1000), e->v[0]);
  EXPECT_EQ(e->VoltageAt(21000), 0.0);
}

// The multisine's lines are whole numbers of cycles over its duration, so
// each is one bin of the duration's DFT: all its energy is in the band (to
// rounding), and its largest sample is the amplitude.
TEST(Excitation, TheMultisineIsAllInItsBandAndPeaksAtItsAmplitude) {
  const auto e = MakeExcitation(Spec(ExcitationKind::kMultisine), 1e-3);
  EXPECT_GT(InBand(e->v, 1e-3, 0.2, 5.0), 1.0 - 1e-12);
  double peak = 0.0;
  for (double v : e->v) peak = std::max(peak, std::abs(v));
  EXPECT_NEAR(peak, 2.0, 1e-12);
  // its phases are the seed's
  ExcitationSpec other = Spec(ExcitationKind::kMultisine);
  other.seed = 8;
  EXPECT_NE(MakeExcitation(other, 1e-3)->v, e->v);
  EXPECT_EQ(MakeExcitation(Spec(ExcitationKind::kMultisine), 1e-3)->v, e->v);
}

// The PRBS: +-A held for whole periods of the clock 2.5 f1 (here 80 ms at
// 1 kHz: 1 / 12.5 Hz); a fair coin, so (Wiener-Khinchin) its spectrum is the
// hold's sinc^2 exactly when its autocorrelation is the triangle A^2 (1 -
// |lag| / H) within a hold and 0 beyond. Over 200 s (2500 holds) a sample
// autocorrelation's standard error is A^2 / sqrt(2500) = 2% of A^2: 4 of
// them (8%) bound each lag checked, and the mean.
TEST(Excitation, ThePrbsIsAFairCoinHeldAtItsClock) {
  ExcitationSpec s = Spec(ExcitationKind::kPrbs);
  s.duration_s = 200.0;
  const auto e = MakeExcitation(s, 1e-3);
  const std::size_t n = e->v.size(), hold = 80;
  for (std::size_t i = 0; i < n; ++i) {
    ASSERT_EQ(std::abs(e->v[i]), 2.0) << i;
    if (i % hold != 0) {
      ASSERT_EQ(e->v[i], e->v[i - 1]) << i;
    }
  }
  const auto r = [&](std::size_t lag) {
    double sum = 0.0;
    for (std::size_t i = 0; i + lag < n; ++i) sum += e->v[i] * e->v[i + lag];
    return sum / static_cast<double>(n - lag) / 4.0;  // in units of A^2
  };
  const double bound = 4.0 / std::sqrt(static_cast<double>(n / hold));
  double mean = 0.0;
  for (double v : e->v) mean += v / 2.0;
  EXPECT_LT(std::abs(mean / static_cast<double>(n)), bound);
  EXPECT_DOUBLE_EQ(r(0), 1.0);
  EXPECT_NEAR(r(hold / 2), 0.5, bound);
  EXPECT_NEAR(r(hold), 0.0, bound);
  EXPECT_NEAR(r(3 * hold), 0.0, bound);
}

TEST(Excitation, ABadSpecNamesItsKey) {
  const auto message = [](ExcitationSpec s) {
    try {
      MakeExcitation(s, 1e-3);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  ExcitationSpec s = Spec(ExcitationKind::kChirp);
  s.f1_hz = 600.0;  // past the 500 Hz Nyquist frequency
  EXPECT_TRUE(
      message(s).starts_with("excitation.band_hz = [0.2, 600]: expected 0 < f0 < f1 <= 500"))
      << message(s);
  s = Spec(ExcitationKind::kChirp);
  s.duration_s = 2.0;  // less than a cycle of 0.2 Hz
  EXPECT_TRUE(message(s).starts_with("excitation.duration_s = 2")) << message(s);
  s = Spec(ExcitationKind::kChirp);
  s.amplitude_v = std::nan("");
  EXPECT_TRUE(message(s).starts_with("excitation.amplitude_v = nan")) << message(s);
}

// The law adds the excitation to the command before its limit: two
// controllers with eq 32's filters (which do not read the command) fed the
// same readings differ by exactly the excitation's sample each period, bit
// for bit.
TEST(Excitation, TheControllerAddsItsSampleToTheCommand) {
  SimulationConfig c = Preset("fig6");
  ControllerParams plain = EffectiveControllerParams(c);
  ControllerParams excited = plain;
  ExcitationSpec s = Spec(ExcitationKind::kMultisine);
  s.start_s = 0.05;
  s.duration_s = 5.0;
  s.amplitude_v = 1.0;
  excited.test_signal.excitation = MakeExcitation(s, plain.period_s);
  Controller a(plain), b(excited);
  for (int k = 0; k < 400; ++k) {
    Measurement m;
    m.t_s = k * 1e-3;
    m.positions << 1e-4 * std::sin(0.01 * k), 1e-3 * std::sin(0.02 * k), -1e-3 * std::sin(0.03 * k);
    const ControllerOutput oa = a.Step(m), ob = b.Step(m);
    ASSERT_FALSE(oa.saturated || ob.saturated) << k;
    // (the law's sum, v + d: the same operation on the same numbers)
    ASSERT_EQ(ob.u_v, oa.u_v + excited.test_signal.excitation->VoltageAt(k)) << "period " << k;
  }
}

constexpr const char* kScenario =
    "preset = \"fig6\"\nduration = 12.0\n\n[excitation]\nkind = \"chirp\"\namplitude_v = 0.5\n"
    "band_hz = [0.2, 2.0]\nstart_s = 2.0\nduration_s = 8.0\nseed = 3\n";

TEST(Excitation, TheScenariosSectionReadsPrintsAndReadsBack) {
  const Scenario s = ParseScenario(kScenario, "e.toml", ".");
  ASSERT_TRUE(s.excitation);
  ASSERT_TRUE(s.config.controller.test_signal.excitation);
  EXPECT_EQ(s.config.controller.test_signal.excitation->v.size(), 8000u);
  EXPECT_EQ(s.excitation->f1_hz, 2.0);
  const Scenario back = ParseScenario(FormatScenario(s), "printed.toml", ".");
  ASSERT_TRUE(back.excitation);
  EXPECT_EQ(back.config.controller.test_signal.excitation->v,
            s.config.controller.test_signal.excitation->v);
  // a band past Nyquist is blamed on its line
  std::string bad = kScenario;
  bad.replace(bad.find("[0.2, 2.0]"), 10, "[0.2, 900.0]");
  try {
    ParseScenario(bad, "e.toml", ".");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("e.toml:7"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("excitation.band_hz"), std::string::npos) << e.what();
  }
}

// Through the program: the generated C says why it has no excitation, and
// `cpdip excite` picks an amplitude that keeps the cart within its share of
// the rail and uses it (within the 2% it settles to), checked by a run of
// this test's own on the model.
TEST(Excitation, TheProgramRefusesItInCAndPicksItsAmplitude) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("cpdip_excite_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string file = (dir / "e.toml").string();
  std::ofstream(file) << kScenario;
  const testing::Result gen =
      testing::RunCli("codegen controller " + file + " --out " + (dir / "gen").string());
  EXPECT_EQ(gen.code, 2) << gen.err;
  EXPECT_NE(gen.err.find("[excitation] is not generated"), std::string::npos) << gen.err;
  const testing::Result r = testing::RunCli("excite " + file + " --rail-fraction 0.3 --json");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json d = nlohmann::json::parse(r.out);
  const testing::Result none = testing::RunCli("excite --preset fig6");
  EXPECT_EQ(none.code, 2);
  EXPECT_NE(none.err.find("has no [excitation]"), std::string::npos) << none.err;
  std::filesystem::remove_all(dir);
  ASSERT_FALSE(d["limited_by_voltage"].get<bool>());

  const Scenario s = ParseScenario(kScenario, "e.toml", ".");
  SimulationConfig c = s.config;
  c.noise_variance.setZero();
  ExcitationSpec e = *s.excitation;
  e.amplitude_v = d["amplitude_v"].get<double>();
  c.controller.test_signal.excitation = MakeExcitation(e, c.controller.period_s);
  c.record = true;
  const SimulationResult run = Simulate(c);
  ASSERT_FALSE(run.fell || run.tripped);
  double peak = 0.0;
  for (const Sample& p : run.trajectory) {
    if (p.t >= 2.0 && p.t <= 10.0) peak = std::max(peak, std::abs(p.x[0]));
  }
  EXPECT_LE(peak, 0.3 * 0.5);
  EXPECT_GE(peak, 0.98 * 0.3 * 0.5);
  EXPECT_NEAR(peak, d["cart_peak_m"].get<double>(), 1e-12);  // (JSON's 17 digits)
}

}  // namespace
}  // namespace cpdip
