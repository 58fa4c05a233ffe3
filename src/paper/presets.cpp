#include "cpdip/paper/presets.hpp"

#include <fmt/format.h>

#include <numbers>

#include "cpdip/core/error.hpp"
#include "cpdip/core/units.hpp"
#include "cpdip/paper/paper.hpp"
#include "cpdip/swingup/setup.hpp"

namespace cpdip {
std::vector<std::string> PresetNames() {
  return {"fig3", "fig6", "fig7", "fig7-literal", "fig8", "swingup"};
}

SimulationConfig Preset(const std::string& name) { return Preset(name, DefaultRig()); }

SimulationConfig Preset(const std::string& name, const Rig& rig, bool plan) {
  SimulationConfig c;
  c.rig = rig;
  c.controller.K = paper::Eq31Gain();
  // the operator lifts the links by hand: a small offset at switch-on
  c.x0 << 0.0, 0.02, -0.02, 0.0, 0.0, 0.0;
  c.duration_s = 20.0;
  if (name == "fig3") {
    c.x0 = paper::Fig3InitialState();
    c.duration_s = 2.0;
    c.angle_limit_rad =
        60.0 * kRadPerDeg;  // the test starts at th1 + th2 = 11.5 deg, th2 = 28.6 deg
  } else if (name == "fig6") {
  } else if (name == "fig7") {
    // the cart's variance read as 1e-6 m^2 (docs/paper.md), the links' as printed
    c.noise_variance << paper::kFig7CartNoiseVarianceRead, paper::kFig7LinkNoiseVariance,
        paper::kFig7LinkNoiseVariance;
  } else if (name == "fig7-literal") {
    c.noise_variance << paper::kFig7CartNoiseVariance, paper::kFig7LinkNoiseVariance,
        paper::kFig7LinkNoiseVariance;
  } else if (name == "swingup") {
    // from hanging: the plan within the rig's limits, tracked through the
    // rig's chain with Fig 7's noise, caught by eq 31's gain
    c.noise_variance << paper::kFig7CartNoiseVarianceRead, paper::kFig7LinkNoiseVariance,
        paper::kFig7LinkNoiseVariance;
    // the estimator the Monte Carlo chose (docs/swingup.md): eq 32's filters
    // on the tracking error through the swing, the Kalman filter once caught
    c.controller.estimator = EstimatorKind::kFiltersThenKalman;
    if (plan) {
      swingup::ApplySwingup(c, swingup::SwingupSpec{});
    } else {
      c.x0 << 0.0, std::numbers::pi, 0.0, 0.0, 0.0, 0.0;  // (the plan's start)
    }
  } else if (name == "fig8") {
    c.controller.test_signal.impulse_amplitude_v = paper::kFig8ImpulseV;
    c.controller.test_signal.impulse_period_s = paper::kFig8ImpulsePeriodS;
    c.controller.test_signal.impulse_width_s = 0.2;  // not in the paper (docs/paper.md: 200 ms)
    c.controller.test_signal.impulse_start_s = 2.0;  // not in the paper
  } else {
    std::string names;
    for (const std::string& n : PresetNames()) names += (names.empty() ? "" : ", ") + n;
    throw InputError(fmt::format("preset \"{}\": expected one of {}", name, names));
  }
  return c;
}

std::string DriveAssumption(const SimulationConfig& c) {
  const ActuatorParams& a = c.rig.actuator;
  const double volts = c.controller.max_voltage_v.value_or(a.max_voltage_v);
  std::string limit;
  if (a.force_limit_n < 1e6) {
    limit = fmt::format(", the force limited to +-{} N", FormatNumber(a.force_limit_n));
  }
  // the drive's lag and dead time (a scenario's drive_delay has a line of its own)
  if (a.lag_s > 0.0) limit += fmt::format(", a {} ms lag", FormatNumber(a.lag_s * 1e3));
  if (a.delay_s > 0.0) limit += fmt::format(", a {} ms dead time", FormatNumber(a.delay_s * 1e3));
  if ((a.lag_s > 0.0 || a.delay_s + c.drive_delay_s > 0.0) && c.controller.tracking) {
    limit += " (the swing-up's plan and its gains leave them out: the simulated rig has them)";
  }
  if (a.model == ActuatorModel::kSpeed) {
    return fmt::format(
        "actuator: speed mode, {} m/s per V into a {} N s/m speed loop, +-{} V{} (the rig's "
        "[actuator])",
        FormatNumber(a.speed_per_volt), FormatNumber(a.speed_loop_gain), FormatNumber(volts),
        limit);
  }
  if (a.newton_per_volt == 1.0 && volts == 10.0 && limit.empty()) {
    return "actuator: force mode, 1 N per V, +-10 V (the paper's circuit: E = u)";
  }
  return fmt::format("actuator: force mode, {} N per V, +-{} V{} (the rig's [actuator])",
                     FormatNumber(a.newton_per_volt), FormatNumber(volts), limit);
}

std::vector<std::string> PresetAssumptions(const std::string& name) {
  std::vector<std::string> a = {
      "gains: the paper's eq 31, K = [31.6228, -152.2980, -363.5368, 28.6113, -40.1372, "
      "-25.3043]",
      DriveAssumption(SimulationConfig{}),
  };
  if (name == "fig3") {
    a.push_back("switch-on at [0, -0.3, 0.5, 0, 0, 0], the Fig 3 test; angle limit 60 deg");
  } else if (name == "swingup") {
    a.push_back(
        "switch-on hanging at rest, [0, pi, 0, 0, 0, 0]; a 5 s plan within 80% of the rig's "
        "max_voltage, the rail's half travel less 0.1 m and link rates of 10 rad/s (IPOPT), "
        "tracked by a time-varying LQR (the paper's Q, R = 0.2 per (N/V)^2 of the drive), the "
        "cart within 0.3 m of the plan, then eq 31's gain; Fig 7's noise (docs/swingup.md)");
    a.push_back(
        "estimator: filters-kalman, eq 32's filters on the tracking error through the swing, "
        "the upright Kalman filter (W the default, V from the noise) from the catch on");
  } else {
    a.push_back("switch-on at th1 = 0.02, th2 = -0.02 rad (the links lifted by hand)");
  }
  if (name == "fig7" || name == "swingup") {
    a.push_back(
        "noise variances 1e-6 m^2 (cart, docs/paper.md decision: 1 mm standard deviation), "
        "1e-5 rad^2 (links, as printed)");
  }
  if (name == "fig7-literal") {
    a.push_back(
        "noise variances read literally: 1e-4 m^2 on the cart (10 mm standard "
        "deviation), 1e-5 rad^2 on the links (docs/paper.md erratum 11: expected to fall)");
  }
  if (name == "fig8") {
    a.push_back(
        "impulses of 1 V for 200 ms every 4 s from t = 2 s, added to the control signal "
        "(the width is not in the paper)");
  }
  return a;
}

}  // namespace cpdip
