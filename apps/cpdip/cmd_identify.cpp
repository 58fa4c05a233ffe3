// cpdip identify [synth]: eq 24's J and b from a recorded free swing, the rig
// update they imply, and synthetic swings to try it on.

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <iostream>
#include <limits>
#include <optional>

#include "cli_util.hpp"
#include "commands.hpp"
#include "cpdip/control/design.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/core/units.hpp"
#include "cpdip/docs/identification.hpp"
#include "cpdip/docs/log_fit.hpp"
#include "cpdip/docs/run_record.hpp"
#include "cpdip/docs/simulation.hpp"
#include "cpdip/ident/log_fit.hpp"
#include "cpdip/ident/pendulum_fit.hpp"
#include "cpdip/ident/rig_update.hpp"
#include "cpdip/io/rig_file.hpp"
#include "cpdip/io/swing_file.hpp"
#include "cpdip/paper/paper.hpp"
#include "cpdip/sim/simulator.hpp"

namespace cpdip::cli {
namespace {

struct IdentifyOptions {
  std::string file, experiment, params, update_rig, out, fit_csv, units = "rad";
  std::string log, csv, fit;  // a logged run's fit (issue 39)
  std::string scenario;       // the run's scenario: its ranges predicted on the fitted rig
  double window = 0.25;
  int max_delay = 10;
  double mass = 0.0, com = 0.0, g = 9.80665, offset = 0.0, max_step_deviation = 0.01;
  std::int64_t counts_per_rev = 0;
  int extra_starts = 1;
  bool json = false;
};

struct SynthOptions {
  std::string experiment, params, out, units = "rad";
  double J = 0.0, b = 0.0, mass = 0.0, com = 0.0, g = 9.80665;
  double release_deg = 90.0, delay = 0.0, duration = 20.0, rate = 1000.0, noise_std = 0.0;
  std::int64_t counts_per_rev = 0;  // absent: the rig's encoder with --experiment, else none
  std::uint64_t seed = 1;
};

// `identify --log RUN.log | --csv RUN.csv --fit KEYS`: rig keys from a logged run
void RunLogFit(const IdentifyOptions& o) {
  if (!o.file.empty() || !o.experiment.empty() || !o.update_rig.empty()) {
    throw InputError(
        "identify: --log/--csv fits a logged run; a swing record, --experiment and "
        "--update-rig are the free swings' (give one or the other)");
  }
  LogFitOptions fo;
  fo.window_s = o.window;
  fo.max_delay_periods = o.max_delay;
  const LoggedRunFit logged = FitLoggedRun(o.log, o.csv, o.params, o.fit, fo);
  const docs::LoadedRun& loaded = logged.loaded;
  const Rig& start = logged.start;
  const LogFit& fit = logged.fit;
  const std::string& source = loaded.run.source;
  if (!o.out.empty()) {
    Rig rig = fit.rig;
    rig.assumptions.push_back(docs::LogFitAssumption(fit, source));
    std::ofstream f(o.out);
    f << FormatRig(rig);
    if (!f) throw InputError(fmt::format("--out {}: cannot write the fitted rig", o.out));
  }
  nlohmann::json calibration = nullptr;
  if (!o.scenario.empty()) {
    const double duration = docs::CalibrationDuration(loaded.run);
    calibration =
        docs::CalibrationJson(ResolveScenario(o.scenario, "", "", "", duration, true, false),
                              o.scenario, loaded.run, start, fit);
  }
  if (o.json) {
    nlohmann::json j = docs::LogFitJson(fit, source, loaded.skipped);
    if (!calibration.is_null()) j["calibration"] = calibration;
    EmitJson(j);
  } else {
    std::cout << docs::LogFitText(fit, source, loaded.skipped);
    if (!calibration.is_null()) std::cout << docs::CalibrationText(calibration);
    if (!o.out.empty()) std::cout << fmt::format("wrote {}\n", o.out);
  }
}

void RunIdentify(const IdentifyOptions& o, const CLI::App& app) {
  if (!o.log.empty() || !o.csv.empty()) {
    RunLogFit(o);
    return;
  }
  if (o.file.empty()) {
    throw InputError(
        "identify: give a swing record (CSV with columns t, theta), or `identify synth` to "
        "write one");
  }
  const bool has_body = app.count("--mass") > 0 || app.count("--com") > 0;
  if (!o.update_rig.empty() && !o.params.empty()) {
    throw InputError("give --params or --update-rig (the rig to read and update), not both");
  }
  if (!o.update_rig.empty() && (o.experiment.empty() || o.out.empty())) {
    throw InputError(
        "--update-rig FILE needs --experiment elbow-locked|bottom-locked (which link the swing "
        "identifies) and --out NEW (where the updated rig goes)");
  }
  if (o.update_rig.empty() && !o.out.empty()) {
    throw InputError("--out NEW writes an updated rig: it needs --update-rig FILE");
  }
  std::optional<SwingExperiment> exp;
  std::optional<Rig> rig;
  PendulumFitOptions fo;
  fo.extra_starts = o.extra_starts;
  if (!o.experiment.empty()) {
    if (has_body || app.count("--g") > 0) {
      throw InputError(
          "give --mass/--com (and --g) or --experiment (which takes them from the rig), not both");
    }
    exp = ParseSwingExperiment(o.experiment, "--experiment");
    rig = LoadRigOption(o.update_rig.empty() ? o.params : o.update_rig);
    const PendulumFitOptions from_rig = ExperimentFitOptions(*rig, *exp);
    fo.mass_kg = from_rig.mass_kg;
    fo.com_m = from_rig.com_m;
    fo.gravity_m_per_s2 = from_rig.gravity_m_per_s2;
  } else {
    if (!o.params.empty()) {
      throw InputError(
          "--params FILE gives the rig for --experiment: add --experiment, or drop it");
    }
    if (app.count("--mass") == 0 || app.count("--com") == 0) {
      throw InputError(
          "identify needs the swinging body's mass and centre of mass: --mass M --com LC, or "
          "--experiment elbow-locked|bottom-locked to take them from the rig");
    }
    fo.mass_kg = o.mass;
    fo.com_m = o.com;
    fo.gravity_m_per_s2 = o.g;
  }
  SwingCsvOptions co;
  co.unit = ParseAngleUnit(o.units, "--units");
  co.counts_per_rev = o.counts_per_rev;
  co.offset_rad = o.offset;
  co.max_step_deviation = o.max_step_deviation;
  const SwingRecord rec = LoadSwingCsv(o.file, co);
  const PendulumFit fit = FitPendulum(rec, fo);

  nlohmann::json doc = FitJson(fit, fo);
  doc["record"] = {{"file", o.file},
                   {"samples", fit.samples},
                   {"sample_period_s", rec.period_s},
                   {"duration_s", static_cast<double>(fit.samples - 1) * rec.period_s}};
  if (exp) doc["experiment"] = std::string(SwingExperimentName(*exp));
  if (!o.fit_csv.empty()) {
    try {
      WriteFitCsv(o.fit_csv, rec, FittedSwing(fit, rec, fo));
    } catch (const InputError& e) {
      throw InputError(fmt::format("--fit-csv {}", e.what()));  // "--fit-csv PATH: cannot write"
    }
    doc["fit_csv"] = o.fit_csv;
  }
  std::optional<RigUpdate> update;
  if (!o.update_rig.empty()) {
    update = ApplySwingFit(*rig, *exp, fit);
    std::ofstream f(o.out);
    f << FormatRig(update->rig);
    if (!f) throw InputError(fmt::format("--out {}: cannot write the updated rig", o.out));
    const bool elbow = *exp == SwingExperiment::kElbowLocked;
    doc["rig_update"] = {{"from", o.update_rig},
                         {"written", o.out},
                         {"link", elbow ? "link1" : "link2"},
                         {"inertia_kg_m2", update->inertia_kg_m2},
                         {"friction_n_m_s_per_rad", update->friction_n_m_s_per_rad},
                         {"note", update->note}};
  }
  if (o.json) {
    EmitJson(doc);
    return;
  }
  std::cout << fmt::format("swing record {}: {} samples every {:.6g} s ({:.3f} s)\n", o.file,
                           fit.samples, rec.period_s,
                           static_cast<double>(fit.samples - 1) * rec.period_s);
  if (exp) std::cout << fmt::format("experiment: {}\n", SwingExperimentName(*exp));
  std::cout << FitText(fit, fo);
  if (!o.fit_csv.empty()) std::cout << fmt::format("wrote {}\n", o.fit_csv);
  if (update) {
    std::cout << fmt::format("wrote {}: {}.inertia = {:.6g} kg m^2, friction = {:.6g} N m s/rad\n",
                             o.out, doc["rig_update"]["link"].get<std::string>(),
                             update->inertia_kg_m2, update->friction_n_m_s_per_rad);
    if (!update->note.empty()) std::cout << "note: " << update->note << "\n";
  }
}

void RunSynth(const SynthOptions& o, const CLI::App& app) {
  SwingSynthesis s;
  if (app.count("--counts-per-rev") > 0 && o.counts_per_rev < 0) {
    throw InputError(fmt::format(
        "--counts-per-rev {}: expected 0 (no quantisation) or the encoder's decoded counts per "
        "revolution",
        o.counts_per_rev));
  }
  std::int64_t counts = app.count("--counts-per-rev") > 0 ? o.counts_per_rev : -1;
  if (!o.experiment.empty()) {
    if (app.count("--mass") > 0 || app.count("--com") > 0 || app.count("--g") > 0) {
      throw InputError(
          "give --mass/--com (and --g) or --experiment (which takes them from the rig), not "
          "both");
    }
    const SwingExperiment e = ParseSwingExperiment(o.experiment, "--experiment");
    const Rig rig = LoadRigOption(o.params);
    // the paper's J, b and the rig's m, lc, g and encoder; the record's
    // delay, noise and sampling come from the options below
    s = PaperSwingSynthesis(rig, e, o.seed);
    if (app.count("--J") > 0) s.J = o.J;
    if (app.count("--b") > 0) s.b = o.b;
    if (counts < 0) counts = s.counts_per_rev;
  } else {
    for (const char* opt : {"--J", "--b", "--mass", "--com"}) {
      if (app.count(opt) == 0) {
        throw InputError(fmt::format(
            "identify synth needs {} (or --experiment to take the paper's swing and the rig's "
            "geometry)",
            opt));
      }
    }
    s.J = o.J;
    s.b = o.b;
    s.mass_kg = o.mass;
    s.com_m = o.com;
    s.gravity_m_per_s2 = o.g;
  }
  s.release_rad = o.release_deg * kRadPerDeg;
  s.record_delay_s = o.delay;
  s.duration_s = o.duration;
  s.rate_hz = o.rate;
  s.counts_per_rev = std::max<std::int64_t>(counts, 0);
  s.noise_std_rad = o.noise_std;
  s.seed = o.seed;
  const AngleUnit unit = ParseAngleUnit(o.units, "--units");
  if (unit == AngleUnit::kCounts && s.counts_per_rev == 0) {
    throw InputError("--units counts needs an encoder: --counts-per-rev N (> 0)");
  }
  SwingRecord rec = SynthesizeSwing(s);  // validates the swing's numbers
  if (o.out.empty()) throw InputError("identify synth: --out FILE.csv is required");
  std::ofstream f(o.out);
  f << FormatSwingCsv(rec, unit, s.counts_per_rev);
  if (!f) throw InputError(fmt::format("--out {}: cannot write", o.out));
  std::cout << fmt::format(
      "wrote {}: {} samples at {} Hz; J = {:.6g} kg m^2, b = {:.6g} N m s/rad, m = {:.6g} kg, "
      "lc = {:.6g} m, released at rest from {} deg {} s before the first sample; encoder {} "
      "counts/rev, noise std {} rad, seed {}\n",
      o.out, rec.theta_rad.size(), o.rate, s.J, s.b, s.mass_kg, s.com_m, o.release_deg, o.delay,
      s.counts_per_rev == 0 ? std::string("none (0)") : std::to_string(s.counts_per_rev),
      o.noise_std, o.seed);
}

}  // namespace

void AddIdentifyCommand(CLI::App& app) {
  static IdentifyOptions opt;
  CLI::App* c = app.add_subcommand(
      "identify", "Fit eq 24 (J, b) to a free-swing record by Nelder-Mead; update a rig");
  c->add_option("file", opt.file, "swing record: CSV with columns t (s) and theta");
  c->add_option("--mass", opt.mass, "the swinging body's mass m, kg");
  c->add_option("--com", opt.com, "pivot to the body's centre of mass lc, m");
  c->add_option("--g", opt.g, "gravity, m/s^2 (default 9.80665; the rig's with --experiment)");
  c->add_option("--experiment", opt.experiment,
                "elbow-locked (J1, b1) or bottom-locked (J2, b2): m, lc from the rig");
  c->add_option("--params", opt.params, "rig file for --experiment (built-in rig if absent)");
  c->add_option("--update-rig", opt.update_rig,
                "rig file to update with the experiment's link inertia and joint friction");
  c->add_option("--out", opt.out,
                "where --update-rig writes the updated rig; with --log/--csv, the fitted rig");
  c->add_option("--units", opt.units, "theta in rad (default), deg or counts");
  c->add_option("--counts-per-rev", opt.counts_per_rev,
                "decoded encoder counts per revolution, for --units counts");
  c->add_option("--offset", opt.offset,
                "rad added to every angle (theta must be 0 with the pendulum hanging)");
  c->add_option("--max-step-deviation", opt.max_step_deviation,
                "largest sampling-step deviation from the mean, as a fraction (default 0.01)");
  c->add_option("--extra-starts", opt.extra_starts,
                "coarse-stage starts on either side of the frequency guess (default 1)");
  c->add_option("--fit-csv", opt.fit_csv,
                "write t,theta,theta_fit,residual (rad; the record beside the fitted model)");
  c->add_option("--log", opt.log,
                "a run's log (cpdip run --log): fit --fit's rig keys to its counts under its "
                "commands (multiple shooting, Ceres)");
  c->add_option("--csv", opt.csv,
                "the same from an exported log (cpdip log export) or a trajectory.csv");
  c->add_option("--fit", opt.fit,
                "with --log/--csv: the rig keys to fit, comma-separated (actuator.delay_s "
                "scanned over whole periods)");
  c->add_option("--window", opt.window, "with --log/--csv: each shooting window, s (default 0.25)");
  c->add_option("--scenario", opt.scenario,
                "with --log/--csv: the run's scenario file; its ranges predicted on the start and "
                "the fitted rig beside the logged, and the gain designed on the fitted rig");
  c->add_option("--max-delay", opt.max_delay,
                "with --log/--csv: the delay scan's range, periods (default 10)");
  c->add_flag("--json", opt.json, "the result as JSON");

  static SynthOptions syn;
  CLI::App* s = c->add_subcommand("synth", "Write a synthetic swing record (eq 24, seeded noise)");
  s->add_option("--experiment", syn.experiment,
                "elbow-locked or bottom-locked: the paper's J, b and the rig's m, lc, encoder");
  s->add_option("--params", syn.params, "rig file for --experiment (built-in rig if absent)");
  s->add_option("--J", syn.J, "moment of inertia about the pivot, kg m^2");
  s->add_option("--b", syn.b, "viscous friction, N m s/rad");
  s->add_option("--mass", syn.mass, "mass m, kg");
  s->add_option("--com", syn.com, "pivot to centre of mass lc, m");
  s->add_option("--g", syn.g, "gravity, m/s^2 (default 9.80665)");
  s->add_option("--release-deg", syn.release_deg, "release angle from hanging, deg (default 90)");
  s->add_option("--delay", syn.delay, "release to first sample, s (default 0)");
  s->add_option("--duration", syn.duration, "record length, s (default 20)");
  s->add_option("--rate", syn.rate, "sampling rate, Hz (default 1000)");
  s->add_option("--counts-per-rev", syn.counts_per_rev,
                "encoder counts per revolution (0: no quantisation; default: none, or the rig's "
                "encoder with --experiment)");
  s->add_option("--noise-std", syn.noise_std, "Gaussian noise std on the angle, rad (default 0)");
  s->add_option("--seed", syn.seed, "noise seed (default 1)");
  s->add_option("--units", syn.units, "write theta in rad (default), deg or counts");
  s->add_option("--out", syn.out, "the CSV to write (required)");
  s->callback([s] { RunSynth(syn, *s); });
  c->callback([c, s] {
    if (!s->parsed()) RunIdentify(opt, *c);
  });
}

}  // namespace cpdip::cli
