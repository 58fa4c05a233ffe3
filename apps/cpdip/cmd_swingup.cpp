// cpdip swingup plan: the swing-up from hanging to upright within the rig's
// limits (issue 26, docs/swingup.md).

#include <fmt/format.h>

#include <cmath>
#include <iostream>
#include <limits>
#include <optional>

#include "cli_util.hpp"
#include "commands.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/io/plan_file.hpp"
#include "cpdip/io/scenario_file.hpp"
#include "cpdip/swingup/plan.hpp"
#include "cpdip/swingup/setup.hpp"

namespace cpdip::cli {

namespace {

constexpr int kInfeasibleExit = 3;  // no plan within the limits (main.cpp's numerical failure)

// the command's own spec: the rig's limits in full (no headroom) for 3 s,
// the links within the trackable rate; a scenario's [swingup] replaces it
swingup::SwingupSpec CommandSpec() {
  swingup::SwingupSpec s;
  s.duration_s = 3.0;
  s.voltage_headroom = 1.0;
  return s;
}

struct PlanOptions {
  std::string scenario, params, from = "down", out;
  bool json = false, needed = true;
  swingup::SwingupSpec spec = CommandSpec();  // the options write into it
  // given on the command line (else a scenario's [swingup] says)
  CLI::Option *duration_opt = nullptr, *min_time_opt = nullptr, *intervals_opt = nullptr,
              *rate_opt = nullptr, *speed_opt = nullptr, *margin_opt = nullptr,
              *headroom_opt = nullptr;
};

// inf (no limit) as null: JSON has no infinity
nlohmann::json Limit(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }

nlohmann::json LimitsJson(const swingup::PlanLimits& L) {
  return {{"max_voltage_v", L.max_voltage_v},
          {"force_limit_n", L.force_limit_n},
          {"rail_half_travel_m", L.rail_half_travel_m},
          {"rail_margin_m", L.rail_margin_m},
          {"max_cart_travel_m", L.MaxCartTravel()},
          {"max_link_rate_rad_s", Limit(L.max_link_rate_rad_s)},
          {"max_cart_speed_m_s", Limit(L.max_cart_speed_m_s)}};
}

std::string LimitText(double v, std::string_view unit) {
  return std::isfinite(v) ? fmt::format("{:g} {}", v, unit) : std::string("none");
}

void RunPlan(const PlanOptions& o) {
  if (!o.scenario.empty() && !o.params.empty()) {
    throw InputError("give a scenario file or --params, not both");
  }
  // a scenario gives its rig, and its [swingup] section the request's
  // defaults (its voltage headroom too); the options given override them
  std::optional<Scenario> scenario;
  if (!o.scenario.empty()) scenario = LoadScenarioFile(o.scenario);
  const Rig rig = scenario ? scenario->config.rig : LoadRigOption(o.params);
  swingup::SwingupSpec spec = o.spec;
  if (scenario && scenario->swingup) {
    spec = *scenario->swingup;
    const swingup::SwingupSpec& given_spec = o.spec;
    const auto given = [](const CLI::Option* opt) { return opt->count() > 0; };
    if (given(o.duration_opt)) spec.duration_s = given_spec.duration_s, spec.min_time = false;
    if (given(o.min_time_opt)) spec.min_time = given_spec.min_time;
    if (given(o.intervals_opt)) spec.intervals = given_spec.intervals;
    if (given(o.rate_opt)) spec.max_link_rate_rad_s = given_spec.max_link_rate_rad_s;
    if (given(o.speed_opt)) spec.max_cart_speed_m_s = given_spec.max_cart_speed_m_s;
    if (given(o.margin_opt)) spec.rail_margin_m = given_spec.rail_margin_m;
    if (given(o.headroom_opt)) spec.voltage_headroom = given_spec.voltage_headroom;
  }
  if (!(spec.voltage_headroom > 0.0 && spec.voltage_headroom <= 1.0)) {
    throw InputError(
        fmt::format("--voltage-headroom {}: expected a fraction of the rig's max_voltage, "
                    "0 < h <= 1 (1: the whole range; a scenario's swing-up leaves 0.2 to the "
                    "feedback)",
                    spec.voltage_headroom));
  }
  const swingup::PlanRequest request = spec.Request(rig);
  const swingup::Plan plan = swingup::PlanSwingUp(rig, request);

  std::optional<swingup::NeededLimits> needed;
  if (!plan.feasible && o.needed) needed = swingup::FindNeededLimits(rig, request);
  if (plan.feasible && !o.out.empty()) WritePlanCsv(o.out, plan);

  const swingup::PlanLimits& L = plan.limits;
  if (o.json) {
    nlohmann::json j = {
        {"rig", rig.name},
        {"feasible", plan.feasible},
        {"duration_s", plan.duration_s},
        {"min_time", request.min_time},
        {"max_abs_u_v", plan.max_abs_u_v},
        {"max_abs_x_m", plan.max_abs_x_m},
        {"max_abs_force_n", plan.max_abs_force_n},
        {"defect_max", plan.defect_max},
        {"energy_v2s", plan.energy_v2s},
        {"intervals", plan.collocation.intervals()},
        {"period_s", plan.period_s},
        {"samples", plan.t.size()},
        {"solver",
         {{"status", plan.solver.status},
          {"iterations", plan.solver.iterations},
          {"time_s", plan.solver.time_s}}},
        {"limits", LimitsJson(L)},
        {"out", plan.feasible && !o.out.empty() ? nlohmann::json(o.out) : nlohmann::json()},
    };
    if (needed) {
      // each with the other limit as the rig has it; null: none up to the search's end
      j["needed"] = {
          {"max_voltage_v",
           needed->max_voltage_v ? nlohmann::json(*needed->max_voltage_v) : nlohmann::json()},
          {"rail_half_travel_m", needed->rail_half_travel_m
                                     ? nlohmann::json(*needed->rail_half_travel_m)
                                     : nlohmann::json()},
          {"max_voltage_searched_v", needed->max_voltage_searched_v},
          {"rail_searched_m", needed->rail_searched_m}};
    }
    EmitJson(j);
  } else {
    std::cout << fmt::format("swing-up plan from hanging for: {}\n", rig.name);
    std::cout << fmt::format(
        "  limits: |u| <= {:g} V, |F| <= {}, |x| <= {:g} m (rail {:g} m less {:g} m), link "
        "rates {}, cart speed {}\n",
        L.max_voltage_v, LimitText(L.force_limit_n < 1e6 ? L.force_limit_n : INFINITY, "N"),
        L.MaxCartTravel(), L.rail_half_travel_m, L.rail_margin_m,
        LimitText(L.max_link_rate_rad_s, "rad/s"), LimitText(L.max_cart_speed_m_s, "m/s"));
    std::cout << fmt::format("  IPOPT: {} after {} iterations in {:.2f} s\n", plan.solver.status,
                             plan.solver.iterations, plan.solver.time_s);
    if (plan.feasible) {
      std::cout << fmt::format(
          "  feasible: T = {:.3f} s{}, {} samples at {:g} ms; peak |u| {:.3f} V, peak |x| {:.3f} "
          "m, peak |F| {:.2f} N, int u^2 dt {:.2f} V^2 s, defects <= {:.1e}\n",
          plan.duration_s, request.min_time ? " (the shortest)" : "", plan.t.size(),
          plan.period_s * 1e3, plan.max_abs_u_v, plan.max_abs_x_m, plan.max_abs_force_n,
          plan.energy_v2s, plan.defect_max);
      if (!o.out.empty()) std::cout << fmt::format("  wrote {}\n", o.out);
    } else {
      std::cout << "  no plan within these limits\n";
      if (needed) std::cout << swingup::NeededLimitsText(*needed, L);
    }
  }
  if (!plan.feasible) {
    std::cout.flush();
    throw ExitStatus{kInfeasibleExit};
  }
}

}  // namespace

void AddSwingupCommand(CLI::App& app) {
  CLI::App* sw = app.add_subcommand("swingup", "the swing-up from hanging (docs/swingup.md)");
  sw->require_subcommand(1);
  static PlanOptions o;
  CLI::App* p = sw->add_subcommand(
      "plan",
      "plan a swing-up from the hanging rest to the upright rest with the cart back at x = 0, "
      "within the rig's voltage, force limit and rail (exit 3 and the limits that would do when "
      "none exists)");
  p->add_option("scenario", o.scenario,
                "scenario file (TOML): its rig, and its [swingup] section's plan (the options "
                "below override it)");
  p->add_option("--params", o.params, "rig file (TOML); default the built-in rig");
  o.duration_opt =
      p->add_option("--duration", o.spec.duration_s, "the plan's duration T, s (default 3)");
  o.min_time_opt = p->add_flag("--min-time", o.spec.min_time,
                               "the shortest T for which a plan exists (0.5 to 10 s)")
                       ->excludes(o.duration_opt);
  p->add_option("--from", o.from, "where the swing starts: down (hanging at rest)")
      ->check(CLI::IsMember({"down"}));
  o.intervals_opt = p->add_option("--intervals", o.spec.intervals,
                                  "collocation intervals N (default 150; at least 10)");
  o.rate_opt = p->add_option(
      "--max-link-rate", o.spec.max_link_rate_rad_s,
      fmt::format("|th1d|, |th2d| at most this, rad/s (default {:g}: a plan the rig's "
                  "filters and the tracking follow; inf: none)",
                  swingup::kTrackableLinkRate));
  o.speed_opt = p->add_option("--max-cart-speed", o.spec.max_cart_speed_m_s,
                              "|xd| at most this, m/s (default inf: none)");
  o.margin_opt = p->add_option("--rail-margin", o.spec.rail_margin_m,
                               "keep |x| this far inside the rail's half travel, m (default 0.1)");
  o.headroom_opt = p->add_option(
      "--voltage-headroom", o.spec.voltage_headroom,
      "the plan's |u| within this fraction of the rig's max_voltage, the rest left to the "
      "feedback (default 1: the whole range; the swingup preset's 0.8)");
  p->add_flag("!--no-needed", o.needed,
              "when no plan exists, do not search for the limits that would make one");
  p->add_option("--out", o.out, "write the plan at the loop's 1 ms as CSV (docs/swingup.md)");
  p->add_flag("--json", o.json, "the result as JSON on stdout");
  p->callback([] { RunPlan(o); });
}

}  // namespace cpdip::cli
