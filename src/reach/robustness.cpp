#include "cpdip/reach/robustness.hpp"

#include <fmt/format.h>

#include <cmath>

#include "cpdip/core/error.hpp"
#include "cpdip/paper/paper.hpp"

namespace cpdip {

namespace {

// The physical maxima of the friction criteria: about two to three times
// what comparable laboratory rigs measure (Quanser's IP02 cart: an equivalent viscous
// friction of 4.3 N s/m; its pendulum's pivot: 0.0024 N m s/rad), so that
// the sweep reaches past a plausible rig, and a Coulomb force of a fifth of
// the built-in drive's 10 N.
constexpr double kMaxCartFriction = 10.0;      // N s/m
constexpr double kMaxCartCoulomb = 2.0;        // N
constexpr double kMaxJointFriction = 0.005;    // N m s/rad
constexpr double kMaxMeasurementNoise = 10.0;  // x Fig 7's variance
constexpr double kMaxDriveDelay = 0.020;       // s
constexpr double kMaxCommandNoise = 1.0;       // V

RobustnessCriterion Range(const std::string& name, const std::string& unit,
                          const std::string& meaning, double nominal, double lo, double hi,
                          std::function<void(SimulationConfig&, double)> apply) {
  RobustnessCriterion c;
  c.name = name;
  c.unit = unit;
  c.meaning = meaning;
  c.nominal = nominal;
  c.lo = lo;
  c.hi = hi;
  c.apply = std::move(apply);
  c.snap = [](double v) { return v; };
  return c;
}

// a rig key at nominal x (1 -+ rel)
RobustnessCriterion Relative(const std::string& name, const std::string& unit,
                             const std::string& meaning, double nominal, double rel,
                             double* (*field)(Rig&)) {
  return Range(name, unit, meaning, nominal, nominal * (1.0 - rel), nominal * (1.0 + rel),
               [field](SimulationConfig& s, double v) { *field(s.rig) = v; });
}

}  // namespace

std::vector<RobustnessCriterion> RobustnessCriteria(const SimulationConfig& base) {
  const Rig& r = base.rig;
  std::vector<RobustnessCriterion> v;
  const double rel = 0.25;
  v.push_back(Relative("cart.mass", "kg", "the cart's mass, +-25%", r.cart.mass_kg, rel,
                       [](Rig& g) { return &g.cart.mass_kg; }));
  v.push_back(Relative("link1.mass", "kg", "link 1's mass, +-25%", r.link1.mass_kg, rel,
                       [](Rig& g) { return &g.link1.mass_kg; }));
  v.push_back(Relative("link2.mass", "kg", "link 2's mass, +-25%", r.link2.mass_kg, rel,
                       [](Rig& g) { return &g.link2.mass_kg; }));
  v.push_back(Relative("link1.com", "m", "link 1's centre of mass from its pivot, +-25%",
                       r.link1.com_m, rel, [](Rig& g) { return &g.link1.com_m; }));
  v.push_back(Relative("link2.com", "m", "link 2's centre of mass from its pivot, +-25%",
                       r.link2.com_m, rel, [](Rig& g) { return &g.link2.com_m; }));
  v.push_back(Relative("link1.length", "m", "link 1's length (where link 2 hangs), +-25%",
                       r.link1.length_m, rel, [](Rig& g) { return &g.link1.length_m; }));
  v.push_back(Range("cart.friction", "N s/m", "the rail's viscous friction, 0 to 10 N s/m",
                    r.cart.friction_n_s_per_m, 0.0, kMaxCartFriction,
                    [](SimulationConfig& s, double x) { s.rig.cart.friction_n_s_per_m = x; }));
  v.push_back(Range("cart.coulomb_friction", "N", "the rail's Coulomb friction, 0 to 2 N",
                    r.cart.coulomb_friction_n, 0.0, kMaxCartCoulomb,
                    [](SimulationConfig& s, double x) { s.rig.cart.coulomb_friction_n = x; }));
  v.push_back(Range("link1.friction", "N m s/rad", "link 1's joint friction, 0 to 0.005 N m s/rad",
                    r.link1.friction_n_m_s_per_rad, 0.0, kMaxJointFriction,
                    [](SimulationConfig& s, double x) { s.rig.link1.friction_n_m_s_per_rad = x; }));
  v.push_back(Range("link2.friction", "N m s/rad", "link 2's joint friction, 0 to 0.005 N m s/rad",
                    r.link2.friction_n_m_s_per_rad, 0.0, kMaxJointFriction,
                    [](SimulationConfig& s, double x) { s.rig.link2.friction_n_m_s_per_rad = x; }));
  // Fig 7's as the fig7 preset runs it (the cart's read as 1e-6 m^2)
  const double fig7 = paper::kFig7CartNoiseVarianceRead;
  v.push_back(Range("noise.measurement", "x Fig 7",
                    "the measurement noise's variance in multiples of Fig 7's as the fig7 preset "
                    "reads it (1e-6 m^2, 1e-5 rad^2), 0 to 10",
                    base.noise_variance[0] / fig7, 0.0, kMaxMeasurementNoise,
                    [](SimulationConfig& s, double x) {
                      s.noise_variance << x * paper::kFig7CartNoiseVarianceRead,
                          x * paper::kFig7LinkNoiseVariance, x * paper::kFig7LinkNoiseVariance;
                    }));
  const bool speed = r.actuator.model == ActuatorModel::kSpeed;
  v.push_back(Range(
      "actuator.gain", "x nominal",
      std::string("the drive's gain (") + (speed ? "speed_per_volt" : "newton_per_volt") +
          ") in multiples of the rig's, 0.5 to 1.5",
      1.0, 0.5, 1.5,
      [base_gain = speed ? r.actuator.speed_per_volt : r.actuator.newton_per_volt, speed](
          SimulationConfig& s, double x) {
        (speed ? s.rig.actuator.speed_per_volt : s.rig.actuator.newton_per_volt) = x * base_gain;
      }));
  {
    const double ts = base.controller.period_s;
    RobustnessCriterion d =
        Range("actuator.delay", "s",
              "the drive's dead time (the rig's actuator.delay_s, a scenario's drive_delay in "
              "it), 0 to 20 ms in whole periods (beside the scenario's computation delay)",
              base.rig.actuator.delay_s + base.drive_delay_s, 0.0, kMaxDriveDelay,
              [](SimulationConfig& s, double x) {
                s.rig.actuator.delay_s = x;
                s.drive_delay_s = 0.0;
              });
    d.snap = [ts](double x) { return std::round(x / ts) * ts; };
    v.push_back(d);
  }
  v.push_back(Range("noise.command", "V",
                    "white noise on the command at the drive, its standard deviation, 0 to 1 V",
                    base.command_noise_v, 0.0, kMaxCommandNoise,
                    [](SimulationConfig& s, double x) { s.command_noise_v = x; }));
  return v;
}

std::vector<std::string> RobustnessCriterionNames() {
  std::vector<std::string> names;
  for (const RobustnessCriterion& c : RobustnessCriteria(SimulationConfig{}))
    names.push_back(c.name);
  return names;
}

std::vector<RobustnessCriterion> SelectCriteria(const SimulationConfig& base,
                                                const std::string& text, const std::string& what) {
  std::vector<RobustnessCriterion> all = RobustnessCriteria(base);
  if (text.empty()) return all;
  std::vector<RobustnessCriterion> chosen;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    std::size_t comma = text.find(',', pos);
    if (comma == std::string::npos) comma = text.size();
    const std::string name = text.substr(pos, comma - pos);
    pos = comma + 1;
    const auto it = std::find_if(all.begin(), all.end(),
                                 [&](const RobustnessCriterion& c) { return c.name == name; });
    if (it == all.end()) {
      throw InputError(fmt::format("{} {}: \"{}\" is not a criterion; expected some of {}", what,
                                   text, name, fmt::join(RobustnessCriterionNames(), ", ")));
    }
    for (const RobustnessCriterion& c : chosen) {
      if (c.name == name) {
        throw InputError(fmt::format("{} {}: \"{}\" is named twice", what, text, name));
      }
    }
    chosen.push_back(*it);
  }
  return chosen;
}

RobustnessResult Robustness(const SimulationConfig& base,
                            const std::vector<RobustnessCriterion>& criteria, int points,
                            Executor& executor, const std::string& points_name) {
  if (points < 2 || points > 1001) {
    throw InputError(
        fmt::format("{} {}: expected 2 to 1001 values per criterion", points_name, points));
  }
  if (criteria.empty()) throw InputError("robustness: expected at least one criterion");
  const SimulationConfig nominal = DesignedFor(base);
  RobustnessResult out;
  std::vector<SimulationConfig> configs;
  for (const RobustnessCriterion& c : criteria) {
    if (!std::isfinite(c.lo) || !std::isfinite(c.hi) || !(c.hi > c.lo)) {
      throw InputError(
          fmt::format("robustness criterion {}: the range {} to {} {} is empty or not finite (the "
                      "scenario's value {} {})",
                      c.name, c.lo, c.hi, c.unit, c.nominal, c.unit));
    }
    RobustnessScore s;
    s.name = c.name;
    s.unit = c.unit;
    s.meaning = c.meaning;
    s.nominal = c.nominal;
    for (int i = 0; i < points; ++i) {
      const double t = static_cast<double>(i) / static_cast<double>(points - 1);
      const double value = c.snap(i + 1 == points ? c.hi : c.lo + t * (c.hi - c.lo));
      s.values.push_back(value);
      SimulationConfig run = nominal;
      c.apply(run, value);
      try {
        ValidateSimulation(run);
      } catch (const InputError& e) {
        throw InputError(
            fmt::format("robustness criterion {} = {:g} {}: {}", c.name, value, c.unit, e.what()));
      }
      configs.push_back(std::move(run));
    }
    out.criteria.push_back(std::move(s));
  }
  const std::vector<Verdict> verdicts = executor.Run(configs);
  std::size_t k = 0;
  double sum = 0.0;
  for (RobustnessScore& s : out.criteria) {
    for (std::size_t i = 0; i < s.values.size(); ++i, ++k) {
      const Verdict& v = verdicts[k];
      s.verdicts.push_back(v);
      s.ran += v.ran ? 1 : 0;
      s.caught += v.caught ? 1 : 0;
    }
    s.score = s.ran > 0 ? static_cast<double>(s.caught) / static_cast<double>(s.ran) : 0.0;
    sum += s.score;
  }
  out.overall = sum / static_cast<double>(out.criteria.size());
  out.partial = executor.stopped();
  return out;
}

}  // namespace cpdip
