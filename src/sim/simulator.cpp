#include "cpdip/sim/simulator.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <thread>
#include <utility>
#include <vector>

#include "cpdip/core/error.hpp"
#include "cpdip/model/brayton_moser.hpp"
#include "cpdip/model/euler_lagrange.hpp"
#include "cpdip/numerics/dopri.hpp"
#include "cpdip/numerics/rk4.hpp"

namespace cpdip {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

void Check(const SimulationConfig& c) {
  Validate(c.rig, "rig \"" + c.rig.name + "\"");
  const auto finite_pos = [](double v) { return v > 0.0 && std::isfinite(v); };
  if (!finite_pos(c.duration_s) || c.duration_s > 1e6) {
    throw InputError(
        fmt::format("duration {} s: expected a finite duration > 0 (at most 1e6 s)", c.duration_s));
  }
  if (!finite_pos(c.period_s) || c.period_s > c.duration_s) {
    throw InputError(
        fmt::format("sample period {} s: expected > 0 and at most the duration", c.period_s));
  }
  if (c.substeps < 1 || c.substeps > 10000) {
    throw InputError(
        fmt::format("substeps {}: expected 1 to 10000 RK4 steps per period", c.substeps));
  }
  if (!c.K.allFinite() || !c.x0.allFinite() || !c.x_ref.allFinite()) {
    throw InputError("the gain K, the initial state and the reference must be finite");
  }
  if (!(c.noise_variance.array() >= 0.0).all() || !c.noise_variance.allFinite()) {
    throw InputError("noise variances must be finite and >= 0");
  }
  if (!finite_pos(c.angle_limit_rad) || !finite_pos(c.rail_limit_m)) {
    throw InputError("the angle limit and the rail limit must be finite and > 0");
  }
  const Disturbances& d = c.disturbances;
  if (!std::isfinite(d.impulse_amplitude_v) || !finite_pos(d.impulse_period_s) ||
      !(d.impulse_width_s >= 0.0) || !std::isfinite(d.impulse_start_s) ||
      !std::isfinite(d.pulse_force_n) || !std::isfinite(d.pulse_start_s) ||
      !(d.pulse_duration_s >= 0.0) || !std::isfinite(d.pulse_duration_s) ||
      !std::isfinite(d.impulse_width_s)) {
    throw InputError("disturbances: amplitudes and times must be finite, periods > 0, widths >= 0");
  }
}

struct Accumulator {
  SimulationSummary s;
  double sx = 0, s1 = 0, s2 = 0, su = 0;
  double last_outside = 0.0;
  bool any_outside = false;
  long saturated = 0;
  void Add(double t, const State& x, double u, bool sat, const State& ref) {
    if (s.samples == 0) {
      s.x_min = s.x_max = x[0];
      s.th1_min = s.th1_max = x[1];
      s.th2_min = s.th2_max = x[2];
      s.u_min = s.u_max = u;
    }
    s.x_min = std::min(s.x_min, x[0]);
    s.x_max = std::max(s.x_max, x[0]);
    s.th1_min = std::min(s.th1_min, x[1]);
    s.th1_max = std::max(s.th1_max, x[1]);
    s.th2_min = std::min(s.th2_min, x[2]);
    s.th2_max = std::max(s.th2_max, x[2]);
    s.u_min = std::min(s.u_min, u);
    s.u_max = std::max(s.u_max, u);
    sx += x[0] * x[0];
    s1 += x[1] * x[1];
    s2 += x[2] * x[2];
    su += u * u;
    saturated += sat ? 1 : 0;
    if (std::abs(x[0] - ref[0]) >= 0.01 || std::abs(x[1] - ref[1]) >= kDeg ||
        std::abs(x[2] - ref[2]) >= kDeg) {
      last_outside = t;
      any_outside = true;
    }
    ++s.samples;
  }
  SimulationSummary Finish(bool fell, double period) {
    const double n = static_cast<double>(std::max<long>(1, s.samples));
    s.x_rms = std::sqrt(sx / n);
    s.th1_rms = std::sqrt(s1 / n);
    s.th2_rms = std::sqrt(s2 / n);
    s.u_rms = std::sqrt(su / n);
    s.saturated_fraction = static_cast<double>(saturated) / n;
    if (!fell) s.settling_time_s = any_outside ? last_outside + period : 0.0;
    return s;
  }
};

// why the run ends at state x, or "" while it goes on: angles from upright,
// the rail, a non-finite state
std::string FallReason(const SimulationConfig& c, const State& x, bool left_bm_domain) {
  const double th12 = x[1] + x[2];
  if (left_bm_domain) {
    return "the state left the Brayton-Moser domain (|th1| or |th1 + th2| reached pi/2)";
  }
  if (!x.allFinite()) return "the state is no longer finite";
  if (std::abs(x[1]) > c.angle_limit_rad) {
    return fmt::format("|th1| = {:.1f} deg passed the {:.1f} deg limit", std::abs(x[1]) / kDeg,
                       c.angle_limit_rad / kDeg);
  }
  if (std::abs(th12) > c.angle_limit_rad) {
    return fmt::format("|th1 + th2| = {:.1f} deg passed the {:.1f} deg limit",
                       std::abs(th12) / kDeg, c.angle_limit_rad / kDeg);
  }
  if (std::abs(x[0]) > c.rail_limit_m) {
    return fmt::format("|x| = {:.3f} m left the rail (+-{} m)", std::abs(x[0]), c.rail_limit_m);
  }
  return {};
}

// ideal runs of the EL plant by RK4 go through IdealLane, one at a time or in
// lockstep groups (SimulateBatch)
bool IsLockstepRun(const SimulationConfig& c) {
  return c.ideal && c.plant == PlantForm::kEulerLagrange && c.integrator == Integrator::kRk4;
}

// One ideal run (exact state feedback, no signal chain), advanced a period at a
// time. Simulate drives one lane, SimulateBatch up to kLanes at once: the lanes'
// arithmetic is independent, so the CPU overlaps their dependency chains (the
// sincos calls and the 3x3 solve) that a single run must wait on. Each lane
// evaluates exactly the same expressions in the same order whether alone or
// grouped, so a run's result is bit-identical either way (tested).
struct IdealLane {
  explicit IdealLane(const SimulationConfig& config)
      : c(config),
        el(config.rig),
        steps(std::lround(config.duration_s / config.period_s)),
        h(config.period_s / config.substeps),
        x(config.x0) {
    if (c.record) result.trajectory.reserve(static_cast<std::size_t>(steps) + 1);
  }

  // Takes sample k (fall check, control, summary); returns whether the plant
  // must now be advanced a period, and marks the run done otherwise.
  bool Sample() {
    const double t = static_cast<double>(k) * c.period_s;
    std::string reason = FallReason(c, x, false);
    if (!reason.empty()) {
      result.fell = true;
      result.fell_at_s = t;
      result.fell_reason = std::move(reason);
      done = true;
      return false;
    }
    u = -(c.K * (x - c.x_ref))(0, 0);
    acc.Add(t, x, u, false, c.x_ref);
    if (c.record) {
      cpdip::Sample s;
      s.t = t;
      s.x = x;
      s.measured = x.head<3>();
      s.estimated = x;
      s.u = u;
      result.trajectory.push_back(s);
    }
    done = k++ == steps;
    return !done;
  }

  SimulationResult Finish() {
    result.summary = acc.Finish(result.fell, c.period_s);
    return std::move(result);
  }

  const SimulationConfig& c;
  const EulerLagrangeModel el;
  const long steps;
  const double h;
  State x;
  double u = 0.0;
  long k = 0;
  bool done = false;
  Accumulator acc;
  SimulationResult result;
};

constexpr int kLanes = 4;  // 4 overlap best on the machines measured (docs/simulation.md)

// one period of L lanes (sharing the number of sub-steps), the RK4 stages
// interleaved lane by lane; the expressions are Rk4Step's (numerics/rk4.hpp)
template <int L>
void AdvanceLanes(const std::array<IdealLane*, kLanes>& lanes, int substeps) {
  for (int i = 0; i < substeps; ++i) {
    std::array<State, L> k1, k2, k3, k4;
    for (int l = 0; l < L; ++l) k1[l] = lanes[l]->el.Derivative(lanes[l]->x, lanes[l]->u);
    for (int l = 0; l < L; ++l) {
      const IdealLane& a = *lanes[l];
      k2[l] = a.el.Derivative(State(a.x + (0.5 * a.h) * k1[l]), a.u);
    }
    for (int l = 0; l < L; ++l) {
      const IdealLane& a = *lanes[l];
      k3[l] = a.el.Derivative(State(a.x + (0.5 * a.h) * k2[l]), a.u);
    }
    for (int l = 0; l < L; ++l) {
      const IdealLane& a = *lanes[l];
      k4[l] = a.el.Derivative(State(a.x + a.h * k3[l]), a.u);
    }
    for (int l = 0; l < L; ++l) {
      IdealLane& a = *lanes[l];
      a.x = a.x + (a.h / 6.0) * (k1[l] + 2.0 * k2[l] + 2.0 * k3[l] + k4[l]);
    }
  }
}

// runs up to kLanes lanes with equal sub-steps to their ends
static_assert(kLanes == 4, "RunLockstep's switch covers 1 to 4 lanes");
void RunLockstep(const std::vector<IdealLane*>& lanes) {
  for (;;) {
    std::array<IdealLane*, kLanes> active{};
    int n = 0;
    for (IdealLane* lane : lanes) {
      if (!lane->done && lane->Sample()) active[static_cast<std::size_t>(n++)] = lane;
    }
    if (n == 0) return;
    const int substeps = active[0]->c.substeps;
    switch (n) {
      case 1:
        AdvanceLanes<1>(active, substeps);
        break;
      case 2:
        AdvanceLanes<2>(active, substeps);
        break;
      case 3:
        AdvanceLanes<3>(active, substeps);
        break;
      default:
        AdvanceLanes<kLanes>(active, substeps);
        break;
    }
  }
}

}  // namespace

SimulationResult Simulate(const SimulationConfig& c) {
  Check(c);
  if (IsLockstepRun(c)) {
    IdealLane lane(c);
    RunLockstep({&lane});
    return lane.Finish();
  }
  const EulerLagrangeModel el(c.rig);
  std::optional<BraytonMoserModel> bm;
  if (c.plant == PlantForm::kBraytonMoser) bm.emplace(c.rig);
  const Encoder enc_x = Encoder::Cart(c.rig.encoders);
  const Encoder enc_1 = Encoder::Link(c.rig.encoders, c.rig.encoders.link1_counts_per_rev);
  const Encoder enc_2 = Encoder::Link(c.rig.encoders, c.rig.encoders.link2_counts_per_rev);
  DerivativeFilter f_x(c.rig.filters.cart_cutoff_hz, c.rig.filters.damping, c.period_s);
  DerivativeFilter f_1(c.rig.filters.link_cutoff_hz, c.rig.filters.damping, c.period_s);
  DerivativeFilter f_2 = f_1;
  const Actuator act{c.rig.actuator};
  GaussianNoise noise(c.seed);

  const long steps = std::lround(c.duration_s / c.period_s);
  const double h = c.period_s / c.substeps;
  SimulationResult result;
  if (c.record) result.trajectory.reserve(static_cast<std::size_t>(steps) + 1);
  Accumulator acc;
  State x = c.x0;
  bool left_bm_domain = false;

  const auto measure = [&](const State& s) {
    Eigen::Vector3d y(enc_x.Read(s[0]), enc_1.Read(s[1]), enc_2.Read(s[2]));
    for (int i = 0; i < 3; ++i) y[i] += noise.Sample(c.noise_variance[i]);
    return y;
  };
  Eigen::Vector3d y0 = Eigen::Vector3d::Zero();
  if (!c.ideal) {
    // the controller switches on with the rig at rest at x0: filters in steady state
    y0 = measure(x);
    f_x.Reset(y0[0]);
    f_1.Reset(y0[1]);
    f_2.Reset(y0[2]);
  }
  for (long k = 0; k <= steps; ++k) {
    const double t = static_cast<double>(k) * c.period_s;
    // a fall ends the run: angles from upright, the rail, a non-finite state
    std::string reason = FallReason(c, x, left_bm_domain);
    if (!reason.empty()) {
      result.fell = true;
      result.fell_at_s = t;
      result.fell_reason = reason;
      break;
    }

    // the controller's sample
    Sample s;
    s.t = t;
    s.x = x;
    double u;
    double force_extra = 0.0;
    if (c.ideal) {
      s.measured = x.head<3>();
      s.estimated = x;
      u = -(c.K * (x - c.x_ref))(0, 0);
    } else {
      s.measured = k == 0 ? y0 : measure(x);  // the switch-on reading is the first sample
      s.estimated << s.measured, f_x.Step(s.measured[0]), f_1.Step(s.measured[1]),
          f_2.Step(s.measured[2]);
      u = act.Saturate(-(c.K * (s.estimated - c.x_ref))(0, 0) + c.disturbances.VoltageAt(t));
      force_extra = c.disturbances.ForceAt(t);
    }
    s.u = u;
    const bool sat = !c.ideal && std::abs(u) >= c.rig.actuator.max_voltage_v;
    acc.Add(t, x, u, sat, c.x_ref);
    if (c.record) result.trajectory.push_back(s);
    if (k == steps) break;

    // the plant over one period, the command held
    if (c.integrator == Integrator::kDormandPrince) {
      const auto f = [&](const State& z) {
        const double force = c.ideal ? u : act.Force(u, z[3]) + force_extra;
        return bm ? bm->MechanicalDerivative(z, force) : el.Derivative(z, force);
      };
      DopriOptions o;
      o.initial_step = h;
      try {
        x = DopriIntegrate(f, x, c.period_s, o);
      } catch (const BmDomainError&) {
        left_bm_domain = true;
      }
    } else if (bm) {
      const auto f = [&](const State& z) {
        const double force = c.ideal ? u : act.Force(u, z[3]) + force_extra;
        return bm->MechanicalDerivative(z, force);
      };
      try {
        for (int i = 0; i < c.substeps; ++i) x = Rk4Step(f, x, h);
      } catch (const BmDomainError&) {
        left_bm_domain = true;
      }
    } else if (c.ideal || c.rig.actuator.model == ActuatorModel::kForce) {
      const double force = c.ideal ? u : act.Force(u, 0.0) + force_extra;
      const auto f = [&](const State& z) { return el.Derivative(z, force); };
      for (int i = 0; i < c.substeps; ++i) x = Rk4Step(f, x, h);
    } else {
      const auto f = [&](const State& z) {
        return el.Derivative(z, act.Force(u, z[3]) + force_extra);
      };
      for (int i = 0; i < c.substeps; ++i) x = Rk4Step(f, x, h);
    }
  }
  result.summary = acc.Finish(result.fell, c.period_s);
  return result;
}

std::vector<SimulationResult> SimulateBatch(const std::vector<SimulationConfig>& configs,
                                            int threads) {
  for (const SimulationConfig& c : configs) Check(c);  // refuse before starting any
  // work items: ideal EL RK4 runs in groups of up to kLanes with equal
  // sub-steps, run in lockstep; every other run alone
  std::vector<std::vector<std::size_t>> items;
  std::map<int, std::vector<std::size_t>> open;  // sub-steps -> the group being filled
  for (std::size_t i = 0; i < configs.size(); ++i) {
    if (!IsLockstepRun(configs[i])) {
      items.push_back({i});
      continue;
    }
    std::vector<std::size_t>& group = open[configs[i].substeps];
    group.push_back(i);
    if (group.size() == static_cast<std::size_t>(kLanes)) items.push_back(std::exchange(group, {}));
  }
  for (auto& [substeps, group] : open) {
    if (!group.empty()) items.push_back(std::move(group));
  }

  std::vector<SimulationResult> out(configs.size());
  const int n = threads > 0 ? threads : std::max(1u, std::thread::hardware_concurrency());
  std::atomic<std::size_t> next{0};
  const auto worker = [&] {
    for (std::size_t w = next++; w < items.size(); w = next++) {
      const std::vector<std::size_t>& item = items[w];
      if (!IsLockstepRun(configs[item[0]])) {
        out[item[0]] = Simulate(configs[item[0]]);
        continue;
      }
      std::vector<IdealLane> lanes;
      lanes.reserve(item.size());
      for (std::size_t i : item) lanes.emplace_back(configs[i]);
      std::vector<IdealLane*> ptrs;
      for (IdealLane& lane : lanes) ptrs.push_back(&lane);
      RunLockstep(ptrs);
      for (std::size_t j = 0; j < item.size(); ++j) out[item[j]] = lanes[j].Finish();
    }
  };
  std::vector<std::thread> pool;
  for (int i = 1; i < n; ++i) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
  return out;
}

Eigen::Matrix<double, 1, 6> PaperEq31Gain() {
  Eigen::Matrix<double, 1, 6> k;
  k << 31.6228, -152.2980, -363.5368, 28.6113, -40.1372, -25.3043;
  return k;
}

std::vector<std::string> PresetNames() { return {"fig3", "fig6", "fig7", "fig7-literal", "fig8"}; }

SimulationConfig Preset(const std::string& name) {
  SimulationConfig c;
  c.K = PaperEq31Gain();
  // the operator lifts the links by hand: a small offset at switch-on
  c.x0 << 0.0, 0.02, -0.02, 0.0, 0.0, 0.0;
  c.duration_s = 20.0;
  if (name == "fig3") {
    c.x0 << 0.0, -0.3, 0.5, 0.0, 0.0, 0.0;
    c.duration_s = 2.0;
    c.angle_limit_rad = 60.0 * kDeg;  // the test starts at th1 + th2 = 11.5 deg, th2 = 28.6 deg
  } else if (name == "fig6") {
  } else if (name == "fig7") {
    c.noise_variance << 1e-6, 1e-5, 1e-5;
  } else if (name == "fig7-literal") {
    c.noise_variance << 1e-4, 1e-5, 1e-5;
  } else if (name == "fig8") {
    c.disturbances.impulse_amplitude_v = 1.0;
    c.disturbances.impulse_period_s = 4.0;
    c.disturbances.impulse_width_s = 0.2;
    c.disturbances.impulse_start_s = 2.0;
  } else {
    std::string names;
    for (const std::string& n : PresetNames()) names += (names.empty() ? "" : ", ") + n;
    throw InputError(fmt::format("preset \"{}\": expected one of {}", name, names));
  }
  return c;
}

std::vector<std::string> PresetAssumptions(const std::string& name) {
  std::vector<std::string> a = {
      "gains: the paper's eq 31, K = [31.6228, -152.2980, -363.5368, 28.6113, -40.1372, "
      "-25.3043]",
      "actuator: force mode, 1 N per V, +-10 V (the paper's circuit: E = u)",
  };
  if (name == "fig3") {
    a.push_back("the Fig 3 test: switched on at [0, -0.3, 0.5, 0, 0, 0], 2 s, angle limit 60 deg");
  } else {
    a.push_back("switch-on at th1 = 0.02, th2 = -0.02 rad (the links lifted by hand), 20 s");
  }
  if (name == "fig7") {
    a.push_back(
        "noise variances 1e-6 m^2 (cart, NOTES.md decision: 1 mm standard deviation), "
        "1e-5 rad^2 (links, as printed)");
  }
  if (name == "fig7-literal") {
    a.push_back(
        "noise variances read literally: 1e-4 m^2 on the cart (10 mm standard "
        "deviation), 1e-5 rad^2 on the links (NOTES.md erratum 11: expected to fall)");
  }
  if (name == "fig8") {
    a.push_back(
        "impulses of 1 V for 200 ms every 4 s from t = 2 s, added to the control signal "
        "(the width is not in the paper)");
  }
  return a;
}

}  // namespace cpdip
