// cpdip report: the paper's pipeline as one self-contained HTML page of
// figures beside their tables (DIR/report.html), with the CSV files its
// figures were drawn from.
//
// The page is a template (web/report.html) into which the build embeds uPlot
// (web/node_modules/uplot, fetched by scripts/deps.sh), the page's own script
// and styles, and this command writes the data as one JSON document. The page
// makes no request: every byte is inline and its Content-Security-Policy
// forbids fetching anything.

#include <fmt/format.h>

#include <Eigen/LU>
#include <chrono>
#include <complex>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>

#include "cli_util.hpp"
#include "commands.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/docs/log_fit.hpp"
#include "cpdip/docs/report.hpp"
#include "cpdip/runtime/log.hpp"

namespace cpdip::cli {
namespace {

struct ReportOptions {
  std::string params;
  std::string out = "report";
  int basin_grid = 41;
  bool json = false;
  // a calibration's section: a logged run, the keys to fit, its scenario
  std::string log, csv, fit, scenario;
  double window = 0.25;
  int max_delay = 10;
};

void RunReport(const ReportOptions& o) {
  const bool calibrated = !o.log.empty() || !o.csv.empty();
  if (!calibrated && (!o.fit.empty() || !o.scenario.empty())) {
    throw InputError(
        "report: --fit and --scenario are a calibration's: give the logged run too "
        "(--calibration RUN.log or --calibration-csv RUN.csv)");
  }
  std::optional<LoggedRunFit> logged;
  docs::ReportCalibration calibration;
  if (calibrated) {
    LogFitOptions fo;
    fo.window_s = o.window;
    fo.max_delay_periods = o.max_delay;
    fo.series = true;
    logged = FitLoggedRun(o.log, o.csv, o.params, o.fit, fo, "--calibration", "--calibration-csv");
    calibration.run = &logged->loaded.run;
    calibration.fit = &logged->fit;
    calibration.skipped = logged->loaded.skipped;
    // a log's events (a tuned run's changes) marked on the figures' time axis
    if (!o.log.empty()) calibration.events = docs::CalibrationEvents(runlog::ScanFile(o.log));
    if (!o.scenario.empty()) {
      const RunRecord& run = logged->loaded.run;
      const double duration = docs::CalibrationDuration(run);
      calibration.ranges =
          docs::CalibrationJson(ResolveScenario(o.scenario, "", "", "", duration, true, false),
                                o.scenario, run, logged->start, logged->fit);
    }
  }
  const docs::ReportAnswer a =
      docs::WriteReport(LoadRigOption(o.params), o.out, o.basin_grid, VersionText(), "--basin-grid",
                        calibrated ? &calibration : nullptr);
  if (o.json) {
    nlohmann::json j = {{"report", a.page.string()},
                        {"bytes", a.bytes},
                        {"csv", a.csv},
                        {"seconds", a.seconds},
                        {"decimation", a.decimation}};
    if (logged)
      j["calibration"] =
          docs::LogFitJson(logged->fit, logged->loaded.run.source, logged->loaded.skipped);
    EmitJson(j);
  } else {
    std::cout << fmt::format("wrote {} ({:.2f} MB) and {} CSV files in {}/ in {:.1f} s\n",
                             a.page.string(), static_cast<double>(a.bytes) / 1e6, a.csv.size(),
                             a.page.parent_path().string(), a.seconds);
  }
}

}  // namespace

void AddReportCommand(CLI::App& app) {
  static ReportOptions rep;
  CLI::App* r = app.add_subcommand(
      "report", "Write DIR/report.html: the paper's pipeline as figures, self-contained, offline");
  r->add_option("--params", rep.params, "rig file (TOML); the built-in rig when absent");
  r->add_option("--out", rep.out, "the folder for report.html and its CSV files (default: report)");
  r->add_option("--basin-grid", rep.basin_grid,
                "initial angles per axis of the basin map (default 41, from 2 to 201)");
  r->add_option("--calibration", rep.log,
                "a run's log (cpdip run --log): add a calibration's section, the keys of --fit "
                "fitted to it (as cpdip identify --log fits them)");
  r->add_option("--calibration-csv", rep.csv,
                "the same from a CSV (cpdip log export, or a simulation's trajectory.csv)");
  r->add_option("--fit", rep.fit, "the rig keys to fit, KEY,KEY,... (cpdip identify --fit)");
  r->add_option("--scenario", rep.scenario,
                "the calibration run's scenario: its ranges predicted on the start and the "
                "fitted rig beside the logged (cpdip identify --scenario)");
  r->add_option("--window", rep.window, "the fit's window, s (default 0.25)");
  r->add_option("--max-delay", rep.max_delay,
                "the dead time's scan, 0 to this many periods (default 10)");
  r->add_flag("--json", rep.json, "say what was written as JSON");
  r->callback([] { RunReport(rep); });
}

}  // namespace cpdip::cli
