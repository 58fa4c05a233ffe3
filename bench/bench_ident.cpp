// BM_IdentifySwing: the eq-24 fit of a 20 s free swing at 1 kHz (issue 6:
// under 0.3 s), and BM_IdentifySwingSciPy, the same fit by SciPy's
// Nelder-Mead with solve_ivp on the same record, timed once in the same run.
#include <benchmark/benchmark.h>

#include <unistd.h>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "bench_util.hpp"
#include "cpdip/control/excitation.hpp"
#include "cpdip/ident/log_fit.hpp"
#include "cpdip/ident/pendulum_fit.hpp"
#include "cpdip/ident/rig_update.hpp"
#include "cpdip/io/swing_file.hpp"
#include "cpdip/paper/presets.hpp"
#include "cpdip/sim/simulator.hpp"

namespace {

// the paper's elbow-locked experiment on the built-in rig: its encoder
// (4000 counts/rev), Fig 7's link noise, a release 13 ms before the first sample
struct Case {
  cpdip::SwingRecord record;
  cpdip::PendulumFitOptions options;
};

const Case& PaperCase() {
  static const Case c = [] {
    const cpdip::Rig rig = cpdip::DefaultRig();
    const auto e = cpdip::SwingExperiment::kElbowLocked;
    return Case{cpdip::SynthesizeSwing(cpdip::PaperSwingSynthesis(rig, e, 1)),
                cpdip::ExperimentFitOptions(rig, e)};
  }();
  return c;
}

void BM_IdentifySwing(benchmark::State& st) {
  const Case& c = PaperCase();
  cpdip::PendulumFit f;
  for (auto _ : st) {
    f = cpdip::FitPendulum(c.record, c.options);
    cpdip_bench::Opaque(f.J);
  }
  st.counters["evaluations"] = static_cast<double>(f.iterations);
  st.counters["J_ppm_off"] =
      1e6 * (f.J / cpdip::PaperSwingFit(cpdip::SwingExperiment::kElbowLocked).J - 1);
}
BENCHMARK(BM_IdentifySwing)->Unit(benchmark::kMillisecond);

void BM_IdentifySwingSciPy(benchmark::State& st) {
  const Case& c = PaperCase();
  const cpdip::PendulumFit guess = cpdip::FitPendulum(c.record, c.options);  // for its first guess
  const auto csv = std::filesystem::temp_directory_path() /
                   ("cpdip_bench_swing_" + std::to_string(::getpid()) + ".csv");
  std::ofstream(csv) << cpdip::FormatSwingCsv(c.record);
  const auto out = std::filesystem::path(csv).replace_extension(".json");
  // the same first guess: the frequency-based w_n and decay, theta and rate at the start
  const std::string cmd = "/usr/bin/python3 " CPDIP_SOURCE_DIR "/bench/scipy_identify.py " +
                          csv.string() + " " + std::to_string(c.options.mass_kg) + " " +
                          std::to_string(c.options.com_m) + " " +
                          std::to_string(c.options.gravity_m_per_s2) + " " +
                          std::to_string(guess.guess_frequency_rad_s) + " " +
                          std::to_string(guess.guess_decay_rate_per_s) + " " +
                          std::to_string(c.record.theta_rad[0]) + " 0 > " + out.string();
  for (auto _ : st) {
    if (std::system(cmd.c_str()) != 0) {
      st.SkipWithError("scipy_identify.py failed (needs Debian's python3-scipy)");
      break;
    }
    std::ifstream in(out);
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    double seconds = 0.0, evals = 0.0, J = 0.0, b = 0.0;
    std::sscanf(text.c_str(), "{\"seconds\": %lf, \"evaluations\": %lf, \"J\": %lf, \"b\": %lf",
                &seconds, &evals, &J, &b);
    st.SetIterationTime(seconds);
    st.counters["evaluations"] = evals;
    st.counters["J_ppm_off"] =
        1e6 * (J / cpdip::PaperSwingFit(cpdip::SwingExperiment::kElbowLocked).J - 1);
  }
  std::filesystem::remove(csv);
  std::filesystem::remove(out);
}
BENCHMARK(BM_IdentifySwingSciPy)->Unit(benchmark::kMillisecond)->UseManualTime()->Iterations(1);

}  // namespace

// BM_IdentifyLog: 7 keys fitted to 30 s of a balanced run's log at 1 kHz
// (30 000 periods; issue 39: at most 10 s, and at most 50 times its
// baseline), and BM_IdentifyLogBaseline, the one simulation that made that
// log, in the same run.
namespace {

struct LogCase {
  cpdip::SimulationConfig config;
  cpdip::RunRecord run;
};

const LogCase& ThirtySeconds() {
  static const LogCase c = [] {
    LogCase l;
    cpdip::SimulationConfig& s = l.config;
    s = cpdip::Preset("fig6");
    s.controller.model_rig = s.rig;
    s.controller.estimator = cpdip::EstimatorKind::kKalman;
    s.rig.actuator.newton_per_volt = 0.8;
    s.rig.actuator.lag_s = 0.004;
    s.rig.actuator.delay_s = 0.002;
    s.rig.cart.coulomb_friction_n = 0.3;
    cpdip::ExcitationSpec e;
    e.amplitude_v = 3.0;
    e.f0_hz = 0.2;
    e.f1_hz = 2.0;
    e.start_s = 0.5;
    e.duration_s = 29.5;
    s.controller.test_signal.excitation = cpdip::MakeExcitation(e, s.controller.period_s);
    s.duration_s = 30.0;
    s.record = true;
    const cpdip::SimulationResult r = cpdip::Simulate(s);
    l.run.source = "bench";
    l.run.period_s = s.controller.period_s;
    for (const cpdip::Sample& p : r.trajectory) {
      if (p.t > 30.0 - 0.5e-3) break;
      l.run.t_s.push_back(p.t);
      l.run.u_v.push_back(p.u);
      l.run.measured.push_back(p.measured);
      l.run.estimate.push_back(p.estimated);
    }
    return l;
  }();
  return c;
}

void BM_IdentifyLog(benchmark::State& st) {
  const LogCase& c = ThirtySeconds();
  cpdip::LogFitOptions o;
  o.keys = {"actuator.newton_per_volt", "actuator.lag_s", "actuator.delay_s", "cart.friction",
            "cart.coulomb_friction",    "link1.friction", "link2.friction"};
  o.max_delay_periods = 5;
  cpdip::LogFit f;
  for (auto _ : st) {
    f = cpdip::FitLog(cpdip::DefaultRig(), c.run, o);
    cpdip_bench::Opaque(f.fitted[0].value);
  }
  st.counters["periods"] = static_cast<double>(f.periods);
  st.counters["iterations"] = f.iterations;
  st.counters["gain_pct_off"] = 100.0 * (f.fitted[0].value / 0.8 - 1.0);
  st.counters["lag_pct_off"] = 100.0 * (f.fitted[1].value / 0.004 - 1.0);
  st.counters["delay_ms"] = 1e3 * f.fitted[2].value;
  st.counters["coulomb_pct_off"] = 100.0 * (f.fitted[4].value / 0.3 - 1.0);
}
BENCHMARK(BM_IdentifyLog)->Unit(benchmark::kMillisecond)->Iterations(1);

void BM_IdentifyLogBaseline(benchmark::State& st) {
  const LogCase& c = ThirtySeconds();
  cpdip::SimulationConfig s = c.config;
  s.record = false;  // (the run alone: the strongest baseline)
  for (auto _ : st) {
    cpdip::SimulationResult r = cpdip::Simulate(s);
    cpdip_bench::Opaque(r.final_state[0]);
  }
}
BENCHMARK(BM_IdentifyLogBaseline)->Unit(benchmark::kMillisecond);

}  // namespace
