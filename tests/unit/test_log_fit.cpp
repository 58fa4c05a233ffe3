// Identification from a logged run (issue 39): the fit's model against the
// Euler-Lagrange model, and rig keys recovered from runs the simulator made
// on a rig that is not the fit's start.

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "../../src/ident/log_model.hpp"
#include "cli_run.hpp"
#include "cpdip/control/controller.hpp"
#include "cpdip/control/excitation.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/docs/log_fit.hpp"
#include "cpdip/ident/log_fit.hpp"
#include "cpdip/model/euler_lagrange.hpp"
#include "cpdip/paper/presets.hpp"
#include "cpdip/sim/simulator.hpp"

namespace cpdip {
namespace {

// The fit's model is the Euler-Lagrange model's equations with the
// coefficients made from the keys in place: equal to it at any state, to
// rounding (the two evaluate the same terms in orders that differ), in both
// friction models.
TEST(LogFit, TheFitsModelIsTheEulerLagrangeModel) {
  for (const FrictionModel fm : {FrictionModel::kPhysical, FrictionModel::kPaper}) {
    Rig rig = DefaultRig();
    rig.friction_model = fm;
    rig.link1.inertia_kg_m2 = 1e-4;
    rig.link2.inertia_kg_m2 = 2e-5;
    rig.link1.friction_n_m_s_per_rad = 3e-3;
    rig.link2.friction_n_m_s_per_rad = 1e-3;
    const EulerLagrangeModel el(rig);
    std::array<double, ident::kConstants> p{};
    p[ident::kCartMass] = rig.cart.mass_kg;
    p[ident::kLink1Mass] = rig.link1.mass_kg;
    p[ident::kLink2Mass] = rig.link2.mass_kg;
    p[ident::kLink1Com] = rig.link1.com_m;
    p[ident::kLink2Com] = rig.link2.com_m;
    p[ident::kLink1Length] = rig.link1.length_m;
    p[ident::kLink1Inertia] = rig.link1.inertia_kg_m2;
    p[ident::kLink2Inertia] = rig.link2.inertia_kg_m2;
    p[ident::kGravity] = rig.gravity_m_per_s2;
    p[ident::kCartFriction] = rig.cart.friction_n_s_per_m;
    p[ident::kLink1Friction] = rig.link1.friction_n_m_s_per_rad;
    p[ident::kLink2Friction] = rig.link2.friction_n_m_s_per_rad;
    p[ident::kNewtonPerVolt] = 1.0;
    ident::Form form;
    form.paper_friction = fm == FrictionModel::kPaper;
    for (int i = 0; i < 50; ++i) {
      State x;
      x << 0.1 * std::sin(i), 3.0 * std::sin(1.3 * i), 2.0 * std::cos(0.7 * i), std::cos(i),
          5.0 * std::sin(2.1 * i), 4.0 * std::cos(1.9 * i);
      const double u = 3.0 * std::sin(0.37 * i);
      const State want = el.Derivative(x, u);
      const State got = ident::Derivative(p, form, x, u);
      for (int j = 0; j < 6; ++j) {
        EXPECT_NEAR(got[j], want[j], 1e-12 * (1.0 + std::abs(want[j]))) << i << " " << j;
      }
    }
  }
}

// A balanced run on a "true" rig that is not the built-in one (a 0.8 N/V
// drive, a 4 ms lag, a 2 ms dead time, 0.3 N of Coulomb friction on the
// rail), its controller the built-in rig's (eq 31's gain), a chirp over
// 0.2 to 2 Hz added; the run as the controller logged it.
RunRecord TrueRun(double noise_scale, std::uint64_t seed, double seconds, double coulomb_n = 0.3) {
  SimulationConfig c = Preset(noise_scale > 0.0 ? "fig7" : "fig6");
  c.noise_variance *= noise_scale;
  c.seed = seed;
  c.controller.model_rig = c.rig;
  // (the Kalman filter: with eq 32's filters eq 31's gain hunts at 8 V RMS
  // behind a drive lag of 4 ms; docs/identification.md)
  c.controller.estimator = EstimatorKind::kKalman;
  c.rig.actuator.newton_per_volt = 0.8;
  c.rig.actuator.lag_s = 0.004;
  c.rig.actuator.delay_s = 0.002;
  c.rig.cart.coulomb_friction_n = coulomb_n;
  ExcitationSpec e;
  e.kind = ExcitationKind::kChirp;
  e.amplitude_v = 3.0;
  e.f0_hz = 0.2;
  e.f1_hz = 2.0;
  e.start_s = 0.5;
  e.duration_s = seconds - 0.5;
  c.controller.test_signal.excitation = MakeExcitation(e, c.controller.period_s);
  c.duration_s = seconds;
  c.record = true;
  const SimulationResult r = Simulate(c);
  EXPECT_FALSE(r.fell || r.tripped) << r.fell_reason << r.trip_reason;
  RunRecord run;
  run.source = "simulated";
  run.period_s = c.controller.period_s;
  for (const Sample& s : r.trajectory) {
    if (s.t > seconds - 0.5 * run.period_s) break;  // (the last sample ends the run)
    run.t_s.push_back(s.t);
    run.u_v.push_back(s.u);
    run.measured.push_back(s.measured);
    run.estimate.push_back(s.estimated);
  }
  return run;
}

// Without noise (the encoders' quantisation only), from the built-in rig:
// the drive's gain, lag and the rail's Coulomb friction within 3% (the
// issue's figure), the dead time exactly.
TEST(LogFit, RecoversTheDriveAndTheRailFromAQuantisedRun) {
  const RunRecord run = TrueRun(0.0, 1, 10.0);
  LogFitOptions o;
  o.keys = {"actuator.newton_per_volt", "actuator.lag_s", "actuator.delay_s",
            "cart.coulomb_friction"};
  o.max_delay_periods = 4;
  const LogFit fit = FitLog(DefaultRig(), run, o);
  ASSERT_EQ(fit.fitted.size(), 4u);
  EXPECT_NEAR(fit.fitted[0].value, 0.8, 0.03 * 0.8) << fit.method;
  EXPECT_NEAR(fit.fitted[1].value, 0.004, 0.03 * 0.004);
  EXPECT_EQ(fit.fitted[2].value, 0.002);
  EXPECT_NEAR(fit.fitted[3].value, 0.3, 0.03 * 0.3);
  EXPECT_EQ(fit.rig.actuator.delay_s, 0.002);
  for (const FittedKey& f : fit.fitted) {
    std::cout << f.key << " " << f.value << " [" << f.ci95_lo << ", " << f.ci95_hi << "]\n";
  }
  std::cout << fit.residual_rms.transpose() << " lag1 " << fit.residual_lag1.transpose() << " x"
            << fit.interval_inflation << " it " << fit.iterations << "\n";
}

// A key whose truth is next to its bound (the rail's viscous friction,
// 0.001 N s/m, beside 0.3 N of Coulomb friction that the fit's smoothed
// model takes some of): the fit converges (by its tolerance, not by its
// iteration limit: Ceres' own bounds crawled here, 50 iterations and not
// converged) and reports the key held at 0 with its interval from 0, or
// free and at least 0; the other keys within 3% as above.
TEST(LogFit, AKeyAtItsBoundIsHeldThereAndTheFitConverges) {
  const RunRecord run = TrueRun(0.0, 1, 10.0);
  Rig start = DefaultRig();
  start.actuator.lag_s = 0.004;
  start.actuator.delay_s = 0.002;
  LogFitOptions o;
  o.keys = {"actuator.newton_per_volt", "cart.friction", "cart.coulomb_friction"};
  const LogFit fit = FitLog(start, run, o);
  for (const FittedKey& f : fit.fitted) {
    std::cout << f.key << " " << f.value << " [" << f.ci95_lo << ", " << f.ci95_hi << "]"
              << (f.at_bound ? " at bound" : "") << "\n";
  }
  std::cout << "iterations " << fit.iterations << "\n";
  EXPECT_TRUE(fit.converged) << fit.iterations;
  EXPECT_NEAR(fit.fitted[0].value, 0.8, 0.03 * 0.8);
  EXPECT_NEAR(fit.fitted[2].value, 0.3, 0.03 * 0.3);
  const FittedKey& c = fit.fitted[1];
  EXPECT_GE(c.value, 0.0);
  EXPECT_GE(c.ci95_lo, 0.0);
  if (c.at_bound) {
    EXPECT_EQ(c.value, 0.0);
    EXPECT_EQ(c.ci95_lo, 0.0);
  }
}

// With Fig 7's noise on the encoders' readings: each key within its stated
// 95% interval, the dead time exactly.
TEST(LogFit, TheTruthLiesInTheIntervalsWithFig7sNoise) {
  const RunRecord run = TrueRun(1.0, 3, 10.0);
  LogFitOptions o;
  o.keys = {"actuator.newton_per_volt", "actuator.lag_s", "actuator.delay_s",
            "cart.coulomb_friction"};
  o.max_delay_periods = 4;
  const LogFit fit = FitLog(DefaultRig(), run, o);
  const double truth[] = {0.8, 0.004, 0.002, 0.3};
  for (std::size_t i = 0; i < 4; ++i) {
    const FittedKey& f = fit.fitted[i];
    std::cout << f.key << " " << f.value << " [" << f.ci95_lo << ", " << f.ci95_hi << "]\n";
    EXPECT_LE(f.ci95_lo, truth[i]) << f.key;
    EXPECT_GE(f.ci95_hi, truth[i]) << f.key;
  }
  std::cout << fit.residual_rms.transpose() << " lag1 " << fit.residual_lag1.transpose() << " x"
            << fit.interval_inflation << "\n";
}

// The intervals' coverage over seeded repetitions: 20 runs of Fig 7's
// noise (seeds 1 to 20, 6 s each), the drive's gain and the rail's Coulomb
// friction fitted (the lag and dead time given: the scan has its own
// test). A 95% interval holds the truth in 16 or more of 20 with
// probability 0.997 (binomial; 15 or fewer: 0.0026), so fewer than 16 says
// the intervals are too narrow, not bad luck (and the seeds are fixed: the
// count is the same on every run).
TEST(LogFit, TheIntervalsHoldTheTruthAbout95PercentOfTheTime) {
  Rig start = DefaultRig();
  start.actuator.lag_s = 0.004;
  start.actuator.delay_s = 0.002;
  LogFitOptions o;
  o.keys = {"actuator.newton_per_volt", "cart.coulomb_friction"};
  const double truth[] = {0.8, 0.3};
  int held[] = {0, 0};
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const LogFit fit = FitLog(start, TrueRun(1.0, seed, 6.0), o);
    for (std::size_t i = 0; i < 2; ++i) {
      const FittedKey& f = fit.fitted[i];
      if (f.ci95_lo <= truth[i] && truth[i] <= f.ci95_hi) ++held[i];
      std::cout << seed << " " << f.key << " " << f.value << " [" << f.ci95_lo << ", " << f.ci95_hi
                << "]\n";
    }
  }
  EXPECT_GE(held[0], 16) << "actuator.newton_per_volt";
  EXPECT_GE(held[1], 16) << "cart.coulomb_friction";
  std::cout << "held the truth: " << held[0] << " and " << held[1] << " of 20\n";
}

// A reading that came late in a real-time run (the controller predicted
// it) is a missing one: of the run's 6 000 periods in 24 windows, one stale
// reading leaves 5 999 fitted, one in every 200 leaves 5 970; the gain as
// from the whole run; a window with fewer than half its readings new is
// left out, and a run of nothing but such windows is refused.
TEST(LogFit, AStaleReadingIsAMissingOne) {
  RunRecord run = TrueRun(0.0, 1, 6.0);
  ASSERT_EQ(run.size(), 6000u);
  Rig start = DefaultRig();
  start.actuator.lag_s = 0.004;
  start.actuator.delay_s = 0.002;
  start.cart.coulomb_friction_n = 0.3;
  LogFitOptions o;
  o.keys = {"actuator.newton_per_volt"};
  run.fresh.assign(run.size(), true);
  run.fresh[1000] = false;
  const LogFit one = FitLog(start, run, o);
  EXPECT_EQ(one.periods, 5999u);
  EXPECT_EQ(one.windows, 24);
  EXPECT_NEAR(one.fitted[0].value, 0.8, 0.03 * 0.8);
  for (std::size_t k = 0; k < run.size(); k += 200) run.fresh[k] = false;
  const LogFit many = FitLog(start, run, o);
  EXPECT_EQ(many.periods, 5970u);
  EXPECT_NEAR(many.fitted[0].value, 0.8, 0.03 * 0.8);
  // the first window's readings all stale but its last 100: left out
  for (std::size_t k = 0; k < 150; ++k) run.fresh[k] = false;
  EXPECT_EQ(FitLog(start, run, o).windows, 23);
  for (std::size_t k = 0; k < run.size(); k += 2) run.fresh[k] = false;
  for (std::size_t k = 1; k < run.size(); k += 4) run.fresh[k] = false;
  try {
    FitLog(start, run, o);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no window of 250 periods (--window 0.25 s) with half "
                                         "its readings new"),
              std::string::npos)
        << e.what();
  }
}

TEST(LogFit, BadRequestsNameWhatIsWrong) {
  const RunRecord run = TrueRun(0.0, 1, 6.0);
  const auto message = [&](std::vector<std::string> keys, double window = 0.25) {
    LogFitOptions o;
    o.keys = std::move(keys);
    o.window_s = window;
    try {
      FitLog(DefaultRig(), run, o);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message({"cart.mas"}).find("cart.mas: not a key of the rig schema"), std::string::npos);
  EXPECT_NE(message({"link2.length"}).find("not in the model of the logged counts"),
            std::string::npos);
  EXPECT_NE(message({"actuator.speed_per_volt"}).find("force mode"), std::string::npos);
  EXPECT_NE(message({"cart.mass"}, 10.0).find("longer than the run"), std::string::npos)
      << message({"cart.mass"}, 10.0);
  // a run without excitation (the rig upright at rest, 0 V): nothing moves,
  // so no key can be told, and each is named
  RunRecord still = run;
  for (std::size_t k = 0; k < still.size(); ++k) {
    still.u_v[k] = 0.0;
    still.measured[k].setZero();
    still.estimate[k].setZero();
  }
  LogFitOptions o;
  o.keys = {"actuator.newton_per_volt", "cart.friction"};
  try {
    FitLog(DefaultRig(), still, o);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(
                  "actuator.newton_per_volt, cart.friction not identifiable from this run"),
              std::string::npos)
        << e.what();
  }
}

// The report's series (LogFitOptions::series): each window's readings as
// the fitted rig simulates them. On a run whose rig the fit's model holds
// exactly (the drive's gain, lag and dead time off the start, no Coulomb
// friction: the fit's smoothed friction is then none), the residual is
// the encoders' rounding alone: a reading floors the position to its
// count and the model reads half a count below, so the residual is
// uniform over a count, its RMS q / sqrt(12) (closed form; within 5%: the
// spread of 6 000 readings' mean square is 1.3%, and the fit's 6 starts a
// window absorb a little of it), and no residual reaches a whole count
// (half a count of rounding, and the fitted starts' error well under
// half). Its RMS is also the fit's own residual RMS (Ceres' residuals at
// the optimum, a second computation of the same numbers, to rounding). The
// start rig (1 N/V, no lag, no dead time) over the same windows, each
// start fitted under it, misses by more than three times as much.
TEST(LogFit, TheSeriesResidualIsTheEncodersRoundingOnAnExactModel) {
  const RunRecord run = TrueRun(0.0, 1, 6.0, 0.0);
  LogFitOptions o;
  o.keys = {"actuator.newton_per_volt", "actuator.lag_s", "actuator.delay_s"};
  o.max_delay_periods = 4;
  o.series = true;
  const Rig start = DefaultRig();
  const LogFit f = FitLog(start, run, o);
  const LogFitSeries& s = f.series;
  ASSERT_EQ(s.period.size(), f.periods);  // (every reading of a simulation is new)
  ASSERT_EQ(s.fitted.size(), s.period.size());
  ASSERT_EQ(s.start.size(), s.period.size());
  ASSERT_EQ(s.window.size(), s.period.size());
  EXPECT_EQ(s.window.back() + 1, f.windows);
  Eigen::Vector3d ms = Eigen::Vector3d::Zero(), ms_start = Eigen::Vector3d::Zero();
  Eigen::Vector3d worst = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < s.period.size(); ++i) {
    const Eigen::Vector3d e = run.measured[s.period[i]] - s.fitted[i];
    ms += e.cwiseAbs2();
    worst = worst.cwiseMax(e.cwiseAbs());
    ms_start += (run.measured[s.period[i]] - s.start[i]).cwiseAbs2();
  }
  const double n = static_cast<double>(s.period.size());
  const Eigen::Vector3d rms = (ms / n).cwiseSqrt(), rms_start = (ms_start / n).cwiseSqrt();
  for (int c = 0; c < 3; ++c) {
    const double q =
        c == 0 ? start.encoders.cart_travel_per_rev_m /
                     (static_cast<double>(start.encoders.cart_counts_per_rev) * 4.0)
               : 2.0 * std::acos(-1.0) /
                     (4.0 * static_cast<double>(c == 1 ? start.encoders.link1_counts_per_rev
                                                       : start.encoders.link2_counts_per_rev));
    ASSERT_TRUE(start.encoders.quadrature);
    EXPECT_NEAR(rms[c], q / std::sqrt(12.0), 0.05 * q / std::sqrt(12.0))
        << "channel " << c << ", a count " << q;
    EXPECT_LT(worst[c], q) << "channel " << c << ", a count " << q;
    EXPECT_NEAR(rms[c], f.residual_rms[c], 1e-9 * q) << "channel " << c;
    // (the start rig's misses are the drive's 20% in gain and 6 ms in timing)
    EXPECT_GT(rms_start[c], 3.0 * rms[c]) << "channel " << c;
  }
}

// Through the program, as a user meets it: a simulation's trajectory.csv
// fitted back (the drive's gain within 3%, the dead time exactly), the
// fitted rig written and read back; a real-time run's log, damaged,
// refused with the first bad byte.
TEST(LogFit, TheProgramFitsARunAndRefusesWhatItCannot) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("cpdip_logfit_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string scenario = (dir / "e.toml").string(), rig = (dir / "true.toml").string();
  std::ofstream(scenario) << "preset = \"fig6\"\nduration = 6.0\n[estimator]\nkind = \"kalman\"\n"
                             "[excitation]\nkind = \"chirp\"\namplitude_v = 3.0\n"
                             "band_hz = [0.2, 2.0]\nstart_s = 0.5\nduration_s = 5.5\n";
  std::ofstream(rig) << testing::RunCli("params").out;
  {
    std::string text = testing::Slurp(rig);
    text.replace(text.find("newton_per_volt = 1.0"), 21, "newton_per_volt = 0.8");
    text.replace(text.find("delay_s = 0.0"), 13, "delay_s = 0.002");
    std::ofstream(rig) << text;
  }
  const testing::Result sim = testing::RunCli("simulate " + scenario + " --params " + rig +
                                              " --out " + (dir / "run").string());
  ASSERT_EQ(sim.code, 0) << sim.err;
  const std::string fitted = (dir / "fitted.toml").string();
  const testing::Result fit = testing::RunCli(
      "identify --csv " + (dir / "run" / "trajectory.csv").string() +
      " --fit actuator.newton_per_volt,actuator.delay_s --max-delay 4 --json --out " + fitted +
      " --scenario " + scenario);
  ASSERT_EQ(fit.code, 0) << fit.err;
  const nlohmann::json j = nlohmann::json::parse(fit.out);
  // the loop closed again: the gain on the fitted rig is `cpdip lqr`'s on it
  const testing::Result lqr =
      testing::RunCli("lqr --params " + fitted + " --discrete --actuator force --json");
  ASSERT_EQ(lqr.code, 0) << lqr.err;
  EXPECT_EQ(j["calibration"]["gain"]["fitted"], nlohmann::json::parse(lqr.out)["K_mechanical"]);
  // and that gain in the loop with the fitted drive's dead time: `cpdip lqr`'s analysis of it
  const auto loop = nlohmann::json::parse(lqr.out)["drive_dynamics"];
  ASSERT_EQ(loop["delay_periods"], 2) << loop.dump();
  EXPECT_EQ(j["calibration"]["gain"]["on_the_fitted_rig"]["fitted"]["spectral_radius"],
            loop["spectral_radius"]);
  EXPECT_EQ(j["calibration"]["gain"]["on_the_fitted_rig"]["fitted"]["phase_margin_deg"],
            loop["margins"]["phase_deg"]);
  for (const char* which : {"logged", "start", "fitted"}) {
    for (const char* ch : {"x_mm", "th1_deg", "th2_deg"}) {
      EXPECT_EQ(j["calibration"]["ranges"][which][ch].size(), 2u) << which << ch;
    }
  }
  // like with like: the run calibrated on its own rig (the start rig the
  // true one) is the same simulation over the same periods of the same
  // readings, so its ranges and RMS are the logged exactly (a comparison of
  // the true state, or of a window a period off, is not)
  const testing::Result own =
      testing::RunCli("identify --csv " + (dir / "run" / "trajectory.csv").string() + " --params " +
                      rig + " --fit actuator.newton_per_volt --json --scenario " + scenario);
  ASSERT_EQ(own.code, 0) << own.err;
  {
    const nlohmann::json c = nlohmann::json::parse(own.out)["calibration"];
    for (const char* ch : {"x_mm", "th1_deg", "th2_deg"}) {
      EXPECT_EQ(c["width_error"]["start"][ch].get<double>(), 0.0) << ch << "\n" << c.dump(1);
      EXPECT_EQ(c["rms_error"]["start"][ch].get<double>(), 0.0) << ch << "\n" << c.dump(1);
      EXPECT_EQ(c["ranges"]["start"][ch], c["ranges"]["logged"][ch]) << ch;
      // the fitted rig among the draws' predictions
      const auto& w = c["spread"]["width_error"][ch];
      EXPECT_LE(w[0].get<double>(), c["width_error"]["fitted"][ch].get<double>()) << ch;
      EXPECT_GE(w[1].get<double>(), c["width_error"]["fitted"][ch].get<double>()) << ch;
    }
    EXPECT_EQ(c["spread"]["draws"], docs::kCalibrationDraws);
  }
  // a scenario of another period than the log's is not the run's
  const std::string slow = (dir / "slow.toml").string();
  std::ofstream(slow) << "preset = \"fig6\"\nperiod = 0.002\n";
  const testing::Result other =
      testing::RunCli("identify --csv " + (dir / "run" / "trajectory.csv").string() +
                      " --fit actuator.newton_per_volt --scenario " + slow);
  EXPECT_EQ(other.code, 2) << other.err;
  EXPECT_NE(other.err.find("the log's period is 0.001 s"), std::string::npos) << other.err;
  const testing::Result no_scenario =
      testing::RunCli("identify --csv " + (dir / "run" / "trajectory.csv").string() +
                      " --fit actuator.newton_per_volt --scenario " + (dir / "none.toml").string());
  EXPECT_EQ(no_scenario.code, 2);
  EXPECT_NE(no_scenario.err.find("none.toml"), std::string::npos) << no_scenario.err;
  EXPECT_NEAR(j["fitted"]["actuator.newton_per_volt"]["value"].get<double>(), 0.8, 0.03 * 0.8);
  EXPECT_EQ(j["fitted"]["actuator.delay_s"]["value"].get<double>(), 0.002);
  for (const char* k : {"x", "th1", "th2"}) EXPECT_TRUE(j["residual_rms"].contains(k)) << k;
  EXPECT_TRUE(j.contains("correlation") && j.contains("periods") && j.contains("method"));
  const testing::Result back = testing::RunCli("params --params " + fitted);
  EXPECT_EQ(back.code, 0) << back.err;
  EXPECT_NE(testing::Slurp(fitted).find("identified from"), std::string::npos);

  // a real-time run of a second, logged, then damaged
  const std::string log = (dir / "run.log").string();
  const testing::Result run =
      testing::RunCli("run --preset fig6 --duration 1 --log " + log + " --json");
  ASSERT_EQ(run.code, 0) << run.err;
  {
    std::fstream f(log, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(20000);
    f.put('\x5a');
  }
  const testing::Result damaged =
      testing::RunCli("identify --log " + log + " --fit actuator.newton_per_volt");
  EXPECT_EQ(damaged.code, 2);
  EXPECT_NE(damaged.err.find("damaged at byte"), std::string::npos) << damaged.err;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace cpdip
