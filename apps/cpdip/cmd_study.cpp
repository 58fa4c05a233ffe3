// cpdip study drive: which speed-mode drives make the paper's observations
// hold together (issue: "the rig as it was"). Over a grid of plausible speed
// gains, velocity-loop bandwidths and force limits of a 400 W servo through
// a belt: do the eq 31 gains balance the linear model, is Fig 3's first
// movement as printed and are the links caught, and how close are Fig 6's
// simulated ranges to the measured ones.

#include <fmt/format.h>

#include <cmath>
#include <iostream>
#include <limits>
#include <numbers>

#include "cli_util.hpp"
#include "commands.hpp"
#include "cpdip/control/analysis.hpp"
#include "cpdip/control/design.hpp"
#include "cpdip/core/units.hpp"
#include "cpdip/docs/simulation.hpp"
#include "cpdip/docs/study.hpp"
#include "cpdip/paper/paper.hpp"
#include "cpdip/paper/presets.hpp"

namespace cpdip::cli {
namespace {

struct StudyOptions {
  std::string params;
  bool json = false;
};

void RunStudy(const StudyOptions& o) {
  const nlohmann::json j = DriveStudy(LoadRigOption(o.params));
  if (o.json) {
    EmitJson(j);
    return;
  }
  std::cout << fmt::format("{:>8} {:>6} {:>6}  {:>6}  {:>12} {:>6}  {:>22} {:>8}\n", "m/s/V", "Hz",
                           "N", "eq31", "Fig 3 first", "caught", "Fig 6 x (mm)", "distance");
  for (const auto& r : j["rows"]) {
    const auto& f = r["fig3_first_movement"];
    const std::string first =
        f.is_null() ? "-"
                    : fmt::format("{}{}{}", f["x"].get<std::string>(), f["th1"].get<std::string>(),
                                  f["th2"].get<std::string>());
    const auto& g = r["fig6_ranges"];
    std::cout << fmt::format(
        "{:>8} {:>6} {:>6}  {:>6}  {:>12} {:>6}  {:>22} {:>8.2f}{}\n",
        r["speed_per_volt"].get<double>(), r["bandwidth_hz"].get<double>(),
        r["force_limit_n"].get<double>(), r["eq31_stable"].get<bool>() ? "stable" : "no", first,
        r["fig3_caught"].get<bool>() ? "yes" : "no",
        g["fell"].get<bool>()
            ? std::string("fell")
            : fmt::format("{:.1f}..{:.1f}", g["x_mm"][0].get<double>(), g["x_mm"][1].get<double>()),
        g["distance"].get<double>(), r["all_hold"].get<bool>() ? "  *" : "");
  }
  std::cout << DriveStudySummary(j);
}

void RunEstimatorStudy(const StudyOptions& o) {
  const nlohmann::json j = EstimatorStudy(LoadRigOption(o.params));
  if (o.json) {
    EmitJson(j);
    return;
  }
  std::cout << EstimatorStudyText(j);
}

}  // namespace

void AddStudyCommand(CLI::App& app) {
  static StudyOptions opt;
  CLI::App* s = app.add_subcommand("study", "Studies over the rig's unknowns");
  CLI::App* d = s->add_subcommand(
      "drive", "Which speed-mode drives make the paper's observations hold together");
  d->add_option("--params", opt.params, "rig file (TOML); the built-in rig when absent");
  d->add_flag("--json", opt.json, "{\"rows\": [...], \"chosen\": {...}} as JSON");
  d->callback([] { RunStudy(opt); });
  static StudyOptions est;
  CLI::App* e = s->add_subcommand(
      "estimator",
      "Eq 32's filters beside the Kalman filter and the EKF: Figs 6-8, fig7-literal, Fig 7 at 1x, "
      "3x and 10x its noise, the basin along Fig 3's ray");
  e->add_option("--params", est.params, "rig file (TOML); the built-in rig when absent");
  e->add_flag("--json", est.json,
              "{\"estimators\", \"cases\": [...], \"basin\", \"fig7_rms_u_ratio\"} as JSON");
  e->callback([] { RunEstimatorStudy(est); });
  s->require_subcommand(1);
}

}  // namespace cpdip::cli
