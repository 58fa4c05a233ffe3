#include "cpdip/docs/excite.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "cpdip/core/error.hpp"
#include "cpdip/sim/simulator.hpp"

namespace cpdip::docs {

namespace {

struct Peaks {
  double cart_m = 0.0, command_v = 0.0;
  bool failed = false;  ///< fell or tripped
};

// the share of the command's limit a designed excitation may take the
// command to: saturation would make the loop's response to it nonlinear
constexpr double kCommandShare = 0.9;

Peaks Measure(SimulationConfig c, const ExcitationSpec& spec, double amplitude_v) {
  ExcitationSpec e = spec;
  e.amplitude_v = amplitude_v;
  c.controller.test_signal.excitation = MakeExcitation(e, c.controller.period_s);
  c.record = true;
  const SimulationResult r = Simulate(c);
  Peaks p;
  p.failed = r.fell || r.tripped;
  for (const Sample& s : r.trajectory) {
    if (s.t < e.start_s || s.t > e.start_s + e.duration_s) continue;
    p.cart_m = std::max(p.cart_m, std::abs(s.x[0] - c.controller.x_ref[0]));
    p.command_v = std::max(p.command_v, std::abs(s.u));
  }
  return p;
}

}  // namespace

ExcitationDesign DesignExcitation(const Scenario& scenario, double rail_fraction) {
  if (!scenario.excitation) {
    throw InputError(fmt::format(
        "excite: scenario \"{}\" has no [excitation]: expected one with its kind, band_hz, "
        "start_s and duration_s (docs/scenario-files.md)",
        scenario.name));
  }
  if (!(rail_fraction > 0.0) || !(rail_fraction <= 1.0)) {
    throw InputError(fmt::format("excite: --rail-fraction {}: expected 0 < f <= 1", rail_fraction));
  }
  if (scenario.config.controller.tracking) {
    throw InputError(
        "excite: the excitation runs while the loop balances; a swing-up scenario "
        "adds none (expected a balance scenario)");
  }
  SimulationConfig c = scenario.config;
  // on the model: no noise of any kind
  c.noise_variance.setZero();
  c.command_noise_v = 0.0;
  const ExcitationSpec& spec = *scenario.excitation;
  c.duration_s = std::max(c.duration_s, spec.start_s + spec.duration_s);
  const double volts = c.controller.max_voltage_v.value_or(c.rig.actuator.max_voltage_v);

  ExcitationDesign d;
  d.rail_fraction = rail_fraction;
  d.half_travel_m = c.rig.rail.half_travel_m;
  const double target = rail_fraction * d.half_travel_m;
  const double command_bound = kCommandShare * volts;
  // how far a run is from its bounds: 1 at the nearer one (each excursion
  // close to linear in the amplitude while the command stays unsaturated)
  const auto load = [&](const Peaks& p) {
    return std::max(p.cart_m / target, p.command_v / command_bound);
  };
  double a = std::min(1.0, volts);
  Peaks p = Measure(c, spec, a);
  ++d.simulations;
  for (int i = 0; i < 12 && p.failed; ++i, ++d.simulations) {
    a *= 0.5;
    p = Measure(c, spec, a);
  }
  if (p.failed) {
    throw InputError(fmt::format(
        "excite: the loop falls or trips with the excitation at every amplitude down to {:.3g} V "
        "on the model: the scenario does not balance with it",
        a));
  }
  // scale towards the nearer bound from below; a step that falls, trips or
  // passes a bound is not kept
  double best = load(p) <= 1.0 ? a : 0.0;
  Peaks best_p = p;
  for (int i = 0; i < 10; ++i) {
    const double l = load(p);
    if (l >= 0.98 && l <= 1.0) break;
    const double next = l > 0.0 ? a / l * (l > 1.0 ? 0.995 : 1.0) : 2.0 * a;
    const Peaks q = Measure(c, spec, next);
    ++d.simulations;
    a = q.failed ? 0.5 * (a + next) : next;
    p = q.failed ? Measure(c, spec, a) : q;
    if (q.failed) ++d.simulations;
    if (!p.failed && load(p) <= 1.0 && a > best) {
      best = a;
      best_p = p;
    }
  }
  if (!(best > 0.0)) {
    throw InputError(
        "excite: no amplitude keeps the cart within its share of the rail and the "
        "command within its limit on the model");
  }
  d.amplitude_v = best;
  d.cart_peak_m = best_p.cart_m;
  d.command_peak_v = best_p.command_v;
  d.limited_by_voltage = best_p.command_v / command_bound > best_p.cart_m / target;
  return d;
}

nlohmann::json ExcitationDesignJson(const ExcitationDesign& d) {
  return {{"amplitude_v", d.amplitude_v},       {"rail_fraction", d.rail_fraction},
          {"half_travel_m", d.half_travel_m},   {"cart_peak_m", d.cart_peak_m},
          {"command_peak_v", d.command_peak_v}, {"limited_by_voltage", d.limited_by_voltage},
          {"simulations", d.simulations}};
}

std::string ExcitationDesignText(const ExcitationDesign& d) {
  std::string t = fmt::format("amplitude_v = {:.4g}\n", d.amplitude_v);
  t += fmt::format(
      "  on the model (no noise): the cart within {:.4f} m of its reference while it runs, "
      "{:.0f}% of the rail's {} m half travel (asked: {:.0f}%); the command up to {:.3g} V\n",
      d.cart_peak_m, 100.0 * d.cart_peak_m / d.half_travel_m, d.half_travel_m,
      100.0 * d.rail_fraction, d.command_peak_v);
  if (d.limited_by_voltage) {
    t += "  held by the command: it reaches 90% of its limit before the cart reaches its share\n";
  }
  t += fmt::format("  ({} simulations)\n", d.simulations);
  return t;
}

}  // namespace cpdip::docs
