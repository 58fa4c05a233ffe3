// cpdip study ranges: which drive and rail bring the paper's printed ranges
// together (docs/paper.md). Eq 31's gain as run on the rig; the plant's
// drive (force or speed mode, its gain, lag and dead time) and the rail's
// friction fitted to Fig 6's printed ranges, Fig 7's (close to Fig 6's, the
// paper says), with Fig 8 wider and Fig 3 as printed.

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <nlopt.hpp>
#include <numbers>

#include "cpdip/core/error.hpp"
#include "cpdip/core/units.hpp"
#include "cpdip/docs/simulation.hpp"
#include "cpdip/docs/study.hpp"
#include "cpdip/paper/paper.hpp"
#include "cpdip/paper/presets.hpp"
#include "cpdip/sim/simulator.hpp"

namespace cpdip::docs {
namespace {

struct Ctx {
  const std::function<double(const std::vector<double>&)>* f;
};

// the speed-mode drive's force limit when the rig has none: a 400 W servo's
// peak through the belt is of this order (docs/simulation.md's drive study
// spans 25 to 400 N)
constexpr double kSpeedForceLimitN = 200.0;

struct Key {
  const char* name;
  const char* unit;
  double lo, hi;
  bool log;  // searched in log (a range over decades)
};

const std::vector<Key>& Keys(ActuatorModel mode) {
  static const std::vector<Key> force = {{"actuator.newton_per_volt", "N/V", 0.3, 30.0, true},
                                         {"actuator.lag_s", "s", 0.0, 0.03, false},
                                         {"cart.coulomb_friction", "N", 0.0, 3.0, false},
                                         {"cart.friction", "N s/m", 0.0, 5.0, false}};
  static const std::vector<Key> speed = {{"actuator.speed_per_volt", "m/s/V", 0.02, 1.0, true},
                                         {"speed_loop_bandwidth_hz", "Hz", 1.0, 100.0, true},
                                         {"actuator.lag_s", "s", 0.0, 0.03, false},
                                         {"cart.coulomb_friction", "N", 0.0, 3.0, false}};
  return mode == ActuatorModel::kSpeed ? speed : force;
}

double FromUnit(const Key& k, double z) {
  z = std::clamp(z, 0.0, 1.0);
  return k.log ? k.lo * std::pow(k.hi / k.lo, z) : k.lo + (k.hi - k.lo) * z;
}
double ToUnit(const Key& k, double v) {
  v = std::clamp(v, k.lo, k.hi);
  return k.log ? std::log(v / k.lo) / std::log(k.hi / k.lo) : (v - k.lo) / (k.hi - k.lo);
}

Rig WithKeys(Rig rig, ActuatorModel mode, const std::vector<double>& v, int delay, double ts) {
  rig.actuator.model = mode;
  rig.actuator.delay_s = delay * ts;
  if (mode == ActuatorModel::kSpeed) {
    rig.actuator.speed_per_volt = v[0];
    rig.actuator.speed_loop_gain = SpeedLoopGainFor(rig, v[1]);
    rig.actuator.lag_s = v[2];
    rig.cart.coulomb_friction_n = v[3];
    if (rig.actuator.force_limit_n >= 1e6) rig.actuator.force_limit_n = kSpeedForceLimitN;
  } else {
    rig.actuator.newton_per_volt = v[0];
    rig.actuator.lag_s = v[1];
    rig.cart.coulomb_friction_n = v[2];
    rig.cart.friction_n_s_per_m = v[3];
  }
  // (Fs = 0: equal to Fc)
  return rig;
}

// the rig's own value of each key (a fit's first start)
std::vector<double> RigValues(const Rig& r, ActuatorModel mode) {
  if (mode == ActuatorModel::kSpeed) {
    return {r.actuator.speed_per_volt, SpeedLoopBandwidthHz(r), r.actuator.lag_s,
            r.cart.coulomb_friction_n};
  }
  return {r.actuator.newton_per_volt, r.actuator.lag_s, r.cart.coulomb_friction_n,
          r.cart.friction_n_s_per_m};
}

struct Outcome {
  double cost = 0.0;
  nlohmann::json terms, widths, ranges, fig3, fell;
};

std::array<double, 3> Widths(const SimulationSummary& m) {
  return {(m.x_max - m.x_min) * 1e3, (m.th1_max - m.th1_min) * kDegPerRad,
          (m.th2_max - m.th2_min) * kDegPerRad};
}

nlohmann::json RangesJson(const SimulationSummary& m) {
  return {{"x_mm", {m.x_min * 1e3, m.x_max * 1e3}},
          {"th1_deg", {m.th1_min * kDegPerRad, m.th1_max * kDegPerRad}},
          {"th2_deg", {m.th2_min * kDegPerRad, m.th2_max * kDegPerRad}}};
}

// Figs 3, 6, 7 and 8 simulated on `rig` (eq 31's gain, each preset's
// chain), and the cost: the squared log-ratios of Figs 6 and 7's widths
// to the targets, Fig 8 narrower than Fig 6 (squared log-ratio), and 1
// for Fig 3's first movement not as printed, 1 for its links not caught,
// 10 to 20 for a balancing run that fell (20 at once, 10 at its end)
Outcome Evaluate(const Rig& rig, const std::array<double, 3>& target,
                 const std::array<double, 3>& target7, const RangeStudyOptions& o) {
  std::vector<SimulationConfig> runs;
  std::vector<std::string> names = {"fig6", "fig7"};
  if (o.with_fig8) names.emplace_back("fig8");
  if (o.with_fig3) names.emplace_back("fig3");
  for (const std::string& p : names) {
    SimulationConfig c = Preset(p);
    c.rig = rig;
    if (p == "fig3") {
      c.record = true;
      c.duration_s = 2.0;
    }
    runs.push_back(c);
  }
  const std::vector<SimulationResult> r = SimulateBatch(runs, 0);
  Outcome out;
  double fig6 = 0.0, fig7 = 0.0, fig8 = 0.0, fell = 0.0;
  const std::array<double, 3> w6 = Widths(r[0].summary), w7 = Widths(r[1].summary);
  for (int c = 0; c < 3; ++c) {
    const auto u = static_cast<std::size_t>(c);
    const double floor = 1e-3 * target[u];  // (a channel that never moves)
    fig6 += std::pow(std::log(std::max(w6[u], floor) / target[u]), 2);
    fig7 += std::pow(std::log(std::max(w7[u], 1e-3 * target7[u]) / target7[u]), 2);
  }
  out.widths["fig6"] = w6;
  out.widths["fig7"] = w7;
  out.ranges["fig6"] = RangesJson(r[0].summary);
  out.ranges["fig7"] = RangesJson(r[1].summary);
  out.fell["fig6"] = r[0].fell;
  out.fell["fig7"] = r[1].fell;
  // a fall: 10, and up to 10 more the sooner it fell (a way out of the
  // region where every run falls, which is flat otherwise)
  const auto fall = [&](const SimulationResult& x, const SimulationConfig& c) {
    if (!x.fell) return 0.0;
    const double at = x.fell_at_s.value_or(0.0);
    return 10.0 + 10.0 * std::clamp(1.0 - at / c.duration_s, 0.0, 1.0);
  };
  fell += fall(r[0], runs[0]) + fall(r[1], runs[1]);
  std::size_t next = 2;
  if (o.with_fig8) {
    const SimulationResult& f8 = r[next++];
    const std::array<double, 3> w8 = Widths(f8.summary);
    for (int c = 0; c < 3; ++c) {
      const auto u = static_cast<std::size_t>(c);
      if (w8[u] < w6[u]) fig8 += std::pow(std::log(w6[u] / std::max(w8[u], 1e-9)), 2);
    }
    out.widths["fig8"] = w8;
    out.ranges["fig8"] = RangesJson(f8.summary);
    out.fell["fig8"] = f8.fell;
    fell += fall(f8, runs[next - 1]);
  }
  double fig3 = 0.0;
  if (o.with_fig3) {
    const SimulationResult& f3 = r[next++];
    const nlohmann::json first = FirstMovement(f3.trajectory, runs.back().x0);
    const bool printed = !first.is_null() && first["as_paper"].get<bool>();
    fig3 = (printed ? 0.0 : 1.0) + (f3.fell ? 1.0 : 0.0);
    out.fig3 = {{"first_movement", first}, {"as_printed", printed}, {"caught", !f3.fell}};
  }
  out.terms = {{"fig6", fig6}, {"fig7", fig7}, {"fig8", fig8}, {"fig3", fig3}, {"fell", fell}};
  out.cost = fig6 + fig7 + fig8 + fig3 + fell;
  return out;
}

}  // namespace

nlohmann::json RangeStudy(const Rig& base, const RangeStudyOptions& o) {
  if (o.max_delay_periods < 0 || o.max_delay_periods > 50) {
    throw InputError(fmt::format("--max-delay {}: expected 0 to 50 periods", o.max_delay_periods));
  }
  if (o.evaluations < 1 || o.evaluations > 100000) {
    throw InputError(fmt::format("--evaluations {}: expected 1 to 100000", o.evaluations));
  }
  if (o.modes.empty()) throw InputError("--modes: expected force, speed or both");
  const paper::Range pr[3] = {paper::kFig6CartMm, paper::kFig6Th1Deg, paper::kFig6Th2Deg};
  const std::array<double, 3> target =
      o.widths ? *o.widths
               : std::array<double, 3>{pr[0].max - pr[0].min, pr[1].max - pr[1].min,
                                       pr[2].max - pr[2].min};
  const std::array<double, 3> target7 = o.fig7_widths ? *o.fig7_widths : target;
  const double ts = Preset("fig6").controller.period_s;
  nlohmann::json fits = nlohmann::json::array(), best = nlohmann::json::object(),
                 near = nlohmann::json::object();
  for (const ActuatorModel mode : o.modes) {
    const std::vector<Key>& keys = Keys(mode);
    const std::size_t n = keys.size();
    const std::string mode_name = mode == ActuatorModel::kSpeed ? "speed" : "force";
    double best_cost = std::numeric_limits<double>::infinity();
    // four starts: the rig's own values (clamped into the bounds), the
    // bounds' centre, and every key at a quarter and at three quarters of
    // its span (a range is a peak: the cost has many valleys)
    std::vector<std::vector<double>> starts = {std::vector<double>(n), std::vector<double>(n, 0.5),
                                               std::vector<double>(n, 0.25),
                                               std::vector<double>(n, 0.75)};
    const char* start_names[] = {"rig", "centre", "quarter", "three quarters"};
    const std::vector<double> own = RigValues(base, mode);
    for (std::size_t i = 0; i < n; ++i) starts[0][i] = ToUnit(keys[i], own[i]);
    for (int d = 0; d <= o.max_delay_periods; ++d) {
      for (std::size_t si = 0; si < starts.size(); ++si) {
        const auto values = [&](const std::vector<double>& z) {
          std::vector<double> v(n);
          for (std::size_t i = 0; i < n; ++i) v[i] = FromUnit(keys[i], z[i]);
          return v;
        };
        int evaluations = 0;
        const std::function<double(const std::vector<double>&)> cost =
            [&](const std::vector<double>& z) {
              const std::vector<double> v = values(z);
              ++evaluations;
              return Evaluate(WithKeys(base, mode, v, d, ts), target, target7, o).cost;
            };
        Ctx ctx{&cost};
        nlopt::opt opt(nlopt::LN_SBPLX, static_cast<unsigned>(n));
        opt.set_lower_bounds(std::vector<double>(n, 0.0));
        opt.set_upper_bounds(std::vector<double>(n, 1.0));
        opt.set_initial_step(0.2);
        opt.set_maxeval(o.evaluations);
        opt.set_xtol_abs(1e-3);  // (a thousandth of each key's span)
        opt.set_min_objective([](const std::vector<double>& z, std::vector<double>&,
                                 void* data) { return (*static_cast<Ctx*>(data)->f)(z); },
                              &ctx);
        std::vector<double> z = starts[si];
        double f = 0.0;
        try {
          opt.optimize(z, f);
        } catch (const nlopt::roundoff_limited&) {
          // (ended where rounding stops it: z is its best)
        }
        const std::vector<double> v = values(z);
        const Outcome at = Evaluate(WithKeys(base, mode, v, d, ts), target, target7, o);
        nlohmann::json kv = nlohmann::json::object();
        for (std::size_t i = 0; i < n; ++i) kv[keys[i].name] = v[i];
        nlohmann::json fit = {{"mode", mode_name},        {"delay_s", d * ts},
                              {"start", start_names[si]}, {"keys", kv},
                              {"cost", at.cost},          {"terms", at.terms},
                              {"widths", at.widths},      {"ranges", at.ranges},
                              {"fell", at.fell},          {"evaluations", evaluations}};
        if (o.with_fig3) fit["fig3"] = at.fig3;
        if (at.cost < best_cost) {
          best_cost = at.cost;
          best[mode_name] = fit;
        }
        fits.push_back(std::move(fit));
      }
    }
    // the keys over this mode's fits (every dead time and start) that end
    // within 0.25 of the best cost (the six widths' log-ratios about 0.2,
    // some 20%, further off each): how far the ranges pin each key down,
    // as far as the fits found valleys
    nlohmann::json spread = nlohmann::json::object();
    const auto near_best = [&](const nlohmann::json& f) {
      return f["mode"] == mode_name && f["cost"].get<double>() <= best_cost + 0.25;
    };
    const auto span = [&](const std::function<double(const nlohmann::json&)>& of) {
      double lo = std::numeric_limits<double>::infinity(), hi = -lo;
      for (const auto& f : fits) {
        if (!near_best(f)) continue;
        lo = std::min(lo, of(f));
        hi = std::max(hi, of(f));
      }
      return nlohmann::json::array({lo, hi});
    };
    for (const Key& k : keys) {
      spread[k.name] = {
          {"range", span([&](const nlohmann::json& f) { return f["keys"][k.name].get<double>(); })},
          {"bounds", {k.lo, k.hi}},
          {"unit", k.unit}};
    }
    spread["actuator.delay_s"] = {
        {"range", span([](const nlohmann::json& f) { return f["delay_s"].get<double>(); })},
        {"bounds", {0.0, o.max_delay_periods * ts}},
        {"unit", "s"}};
    int count = 0;
    for (const auto& f : fits) count += near_best(f) ? 1 : 0;
    spread["fits"] = count;
    near[mode_name] = spread;
  }
  // Fig 6's cart centre: a range's middle, not its width; held by eq 31's
  // K1 at rest only against a steady force, whose command is K1 x
  const double centre_m = 0.5 * (pr[0].min + pr[0].max) * 1e-3;
  const double k1 = paper::Eq31Gain()(0, 0);
  return {{"printed",
           {{"x_mm", {pr[0].min, pr[0].max}},
            {"th1_deg", {pr[1].min, pr[1].max}},
            {"th2_deg", {pr[2].min, pr[2].max}}}},
          {"widths", target},
          {"fig7_widths", target7},
          {"fits", fits},
          {"best", best},
          {"near_best", near},
          {"offset",
           {{"x_centre_mm", centre_m * 1e3},
            {"steady_command_v", -k1 * centre_m},
            {"note",
             "the cart's printed centre is a range's middle, not its width: eq 31 holds the "
             "cart there at rest only against a steady force, which its command then cancels "
             "(-K1 x); no drive dynamics or friction of the fit gives a steady force"}}},
          {"method",
           fmt::format("eq 31's gain; the plant's drive and rail fitted by NLopt's Subplex ({} "
                       "evaluations a fit, each of Figs 3 (2 s), 6, 7 and 8 simulated), from "
                       "four starts (the rig's values, the bounds' centre, every key at a "
                       "quarter and at three quarters of its span) at each dead time "
                       "of 0 to {} periods; cost: the squared log-ratios of Figs 6 and 7's "
                       "simulated widths (the true state's) to the printed ones, Fig 8 "
                       "narrower than Fig 6 likewise, 1 each for Fig 3's first movement not "
                       "as printed and its links not caught, 10 to 20 for a balancing run that "
                       "fell (the sooner, the more)",
                       o.evaluations, o.max_delay_periods)}};
}

std::string RangeStudyText(const nlohmann::json& j) {
  const auto w = j["widths"];
  std::string s = fmt::format(
      "the drive and the rail fitted to the printed ranges' widths: x {:.4g} mm, th1 {:.4g} deg, "
      "th2 {:.4g} deg (Fig 6; Fig 7's read as the same)\n",
      w[0].get<double>(), w[1].get<double>(), w[2].get<double>());
  s += fmt::format("  {:<6} {:>6}  {:>8}  {:<60} {:>24}  {}\n", "mode", "delay", "cost", "keys",
                   "Fig 6 widths", "Fig 3");
  for (const auto& f : j["fits"]) {
    std::string keys;
    for (const auto& [k, v] : f["keys"].items()) {
      keys += fmt::format("{}{}={:.4g}", keys.empty() ? "" : " ", k.substr(k.find('.') + 1),
                          v.get<double>());
    }
    const auto& w6 = f["widths"]["fig6"];
    std::string fig3 = "-";
    if (f.contains("fig3")) {
      fig3 = fmt::format("{}{}", f["fig3"]["as_printed"].get<bool>() ? "as printed" : "not",
                         f["fig3"]["caught"].get<bool>() ? ", caught" : ", falls");
    }
    s += fmt::format("  {:<6} {:>4.0f}ms  {:>8.4f}  {:<60} {:>7.1f} {:>6.2f} {:>6.2f}  {}\n",
                     f["mode"].get<std::string>(), 1e3 * f["delay_s"].get<double>(),
                     f["cost"].get<double>(), keys, w6[0].get<double>(), w6[1].get<double>(),
                     w6[2].get<double>(), fig3);
  }
  for (const auto& [mode, f] : j["best"].items()) {
    s += fmt::format("best in {} mode: cost {:.4f} (", mode, f["cost"].get<double>());
    std::string terms;
    for (const auto& [k, v] : f["terms"].items()) {
      terms += fmt::format("{}{} {:.3g}", terms.empty() ? "" : ", ", k, v.get<double>());
    }
    s += terms + ")\n";
    s += fmt::format("  {} of the fits within 0.25 of it; their keys:\n",
                     j["near_best"][mode]["fits"].get<int>());
    for (const auto& [k, v] : j["near_best"][mode].items()) {
      if (k == "fits") continue;
      s += fmt::format("    {:<26} {:.4g} .. {:.4g} {} (bounds {:.4g} .. {:.4g})\n", k,
                       v["range"][0].get<double>(), v["range"][1].get<double>(),
                       v["unit"].get<std::string>(), v["bounds"][0].get<double>(),
                       v["bounds"][1].get<double>());
    }
  }
  s += fmt::format(
      "the cart's centre {:.1f} mm: eq 31 holds it at rest only against a steady "
      "{:.2f} V\n",
      j["offset"]["x_centre_mm"].get<double>(), j["offset"]["steady_command_v"].get<double>());
  return s;
}

}  // namespace cpdip::docs
