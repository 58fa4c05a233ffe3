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
#include <sstream>

#include "cli_util.hpp"
#include "commands.hpp"
#include "cpdip/docs/report.hpp"

namespace cpdip::cli {
namespace {

struct ReportOptions {
  std::string params;
  std::string out = "report";
  int basin_grid = 41;
  bool json = false;
};

void RunReport(const ReportOptions& o) {
  const docs::ReportAnswer a =
      docs::WriteReport(LoadRigOption(o.params), o.out, o.basin_grid, VersionText());
  if (o.json) {
    EmitJson({{"report", a.page.string()},
              {"bytes", a.bytes},
              {"csv", a.csv},
              {"seconds", a.seconds},
              {"decimation", a.decimation}});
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
  r->add_flag("--json", rep.json, "say what was written as JSON");
  r->callback([] { RunReport(rep); });
}

}  // namespace cpdip::cli
