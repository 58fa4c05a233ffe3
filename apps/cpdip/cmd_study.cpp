// cpdip study drive: which speed-mode drives make the paper's observations
// hold together (issue: "the rig as it was"). Over a grid of plausible speed
// gains, velocity-loop bandwidths and force limits of a 400 W servo through
// a belt: do the eq 31 gains balance the linear model, is Fig 3's first
// movement as printed and are the links caught, and how close are Fig 6's
// simulated ranges to the measured ones.

#include <fmt/format.h>

#include <array>
#include <cmath>
#include <iostream>
#include <limits>
#include <numbers>

#include "cli_util.hpp"
#include "commands.hpp"
#include "cpdip/control/analysis.hpp"
#include "cpdip/control/design.hpp"
#include "cpdip/core/error.hpp"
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

struct RangeOptions {
  std::string params, modes = "force,speed", widths, fig7_widths, figures = "3,6,7,8";
  int max_delay = 4;
  int evaluations = 300;
  bool json = false;
};

void RunRangeStudy(const RangeOptions& o) {
  RangeStudyOptions so;
  so.modes.clear();
  for (std::size_t pos = 0; pos <= o.modes.size();) {
    std::size_t comma = o.modes.find(',', pos);
    if (comma == std::string::npos) comma = o.modes.size();
    const std::string m = o.modes.substr(pos, comma - pos);
    if (m == "force") {
      so.modes.push_back(ActuatorModel::kForce);
    } else if (m == "speed") {
      so.modes.push_back(ActuatorModel::kSpeed);
    } else {
      throw InputError(
          fmt::format("--modes {}: \"{}\" is not a drive mode: expected force, speed "
                      "or force,speed",
                      o.modes, m));
    }
    pos = comma + 1;
  }
  so.max_delay_periods = o.max_delay;
  so.evaluations = o.evaluations;
  const auto widths = [](const char* option, const std::string& text) {
    const std::vector<double> w = ParseNumberList(option, text, 3);
    for (double v : w) {
      if (!(v > 0.0)) {
        throw InputError(
            fmt::format("{} {}: expected three widths above 0 (x mm, th1 deg, th2 "
                        "deg)",
                        option, text));
      }
    }
    return std::array<double, 3>{w[0], w[1], w[2]};
  };
  if (!o.widths.empty()) so.widths = widths("--widths", o.widths);
  if (!o.fig7_widths.empty()) so.fig7_widths = widths("--fig7-widths", o.fig7_widths);
  const std::vector<double> figures = ParseNumberList("--figures", o.figures, 0);
  so.with_fig3 = so.with_fig8 = false;
  bool six = false, seven = false;
  for (double f : figures) {
    if (f == 3) {
      so.with_fig3 = true;
    } else if (f == 8) {
      so.with_fig8 = true;
    } else if (f == 6) {
      six = true;
    } else if (f == 7) {
      seven = true;
    } else {
      throw InputError(fmt::format("--figures {}: {} is not one of 3, 6, 7, 8", o.figures, f));
    }
  }
  if (!six || !seven) {
    throw InputError(
        fmt::format("--figures {}: 6 and 7 are the fit's (their widths); expected "
                    "them, and 3 and 8 as wanted",
                    o.figures));
  }
  const nlohmann::json j = RangeStudy(LoadRigOption(o.params), so);
  if (o.json) {
    EmitJson(j);
    return;
  }
  std::cout << RangeStudyText(j);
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
  static RangeOptions ranges;
  CLI::App* r = s->add_subcommand(
      "ranges",
      "The drive (force or speed mode, gain, lag, dead time) and the rail's friction fitted to "
      "the paper's printed ranges (Figs 6 and 7, with Fig 8 wider and Fig 3 as printed)");
  r->add_option("--params", ranges.params, "rig file (TOML); the built-in rig when absent");
  r->add_option("--modes", ranges.modes, "the drive modes to fit: force, speed (default both)");
  r->add_option("--max-delay", ranges.max_delay,
                "the dead time's scan: 0 to this many periods (default 4)");
  r->add_option("--evaluations", ranges.evaluations,
                "simulations of the four figures per fit (default 300)");
  r->add_option("--widths", ranges.widths,
                "the widths to fit, x mm, th1 deg, th2 deg (default Fig 6's printed: 33,4.5,2.67)");
  r->add_option("--fig7-widths", ranges.fig7_widths, "Fig 7's (default: the same as --widths)");
  r->add_option("--figures", ranges.figures,
                "the figures in the cost: 6 and 7 (their widths), and 3 (first movement, caught) "
                "and 8 (wider than 6) when listed (default 3,6,7,8)");
  r->add_flag("--json", ranges.json,
              "{\"printed\", \"widths\", \"fits\", \"best\", \"near_best\", \"offset\", "
              "\"method\"} as JSON");
  r->callback([] { RunRangeStudy(ranges); });
  s->require_subcommand(1);
}

}  // namespace cpdip::cli
