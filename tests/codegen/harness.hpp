#pragma once
// What the generated controllers are checked against (tests/codegen): the
// C++ Controller and Supervisor of a preset as `cpdip run` would run them,
// the rig in the loop, the recorded runs, and the float code's a-priori
// bound. Shared by test_codegen.cpp and the emulated Cortex-M's vectors
// (vectors_main.cpp).

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "cpdip/codegen/float_bound.hpp"
#include "cpdip/control/controller.hpp"
#include "cpdip/control/derivative_filter.hpp"
#include "cpdip/docs/run.hpp"
#include "cpdip/io/scenario_file.hpp"
#include "cpdip/loop/supervisor.hpp"
#include "cpdip/paper/presets.hpp"
#include "cpdip/plant/simulated_plant.hpp"
#include "cpdip/sim/simulator.hpp"
#include "registry.h"  // every generated controller (tests/codegen/CMakeLists.txt)

namespace cpdip::codegen_test {

/// What `cpdip codegen controller --preset NAME` generated from.
struct Reference {
  Scenario scenario;
  rt::RunnerConfig run;
  SimulatedPlantParams plant;
};

inline Reference ReferenceOf(const std::string& preset) {
  const bool file = preset.ends_with(".toml");
  Reference r{file ? LoadScenarioFile(preset) : PresetScenario(preset), {}, {}};
  r.run = docs::RunnerConfigFor(r.scenario.config);
  r.plant = EffectivePlantParams(r.scenario.config);
  return r;
}

/// One period's input: the encoders' counts and the healthy flag.
struct Reading {
  std::array<std::int32_t, 3> counts{};
  bool healthy = true;
  double t_s = 0.0;  // the plant's clock (the C++ test signal reads it)
};

inline std::array<std::int32_t, 3> Counts(const ControllerParams& c,
                                          const Eigen::Vector3d& positions) {
  std::array<std::int32_t, 3> n{};
  for (int i = 0; i < 3; ++i) {
    n[i] = static_cast<std::int32_t>(std::round(positions[i] / c.resolution[i]) - c.zero_counts[i]);
  }
  return n;
}

/// The rig in the loop at Ts with a controller given as a function of the
/// counts (the C++ or a generated one): the readings, the commands, the states.
struct LoopRun {
  std::vector<Reading> readings;
  std::vector<State> states;
  bool fell = false;
  std::string why;
};

inline LoopRun RunLoop(const Reference& ref,
                       const std::function<double(const Reading&, long)>& control,
                       double duration_s) {
  const SimulationConfig& cfg = ref.scenario.config;
  SimulatedPlant plant(ref.plant, cfg.x0);
  const double ts = ref.run.controller.period_s;
  const long n = std::lround(duration_s / ts);
  const double rail = EffectiveRailLimit(cfg);
  const bool swing = cfg.controller.tracking != nullptr;
  const long plan_n = swing ? cfg.controller.tracking->samples() : 0;
  LoopRun run;
  for (long k = 0; k < n; ++k) {
    const State& x = plant.state();
    // the simulator's fall verdict (upright), from the swing's catch on
    if (!x.allFinite() || std::abs(x[0]) > rail) {
      run.fell = true;
      run.why = "off the rail or not finite";
      break;
    }
    if (k >= plan_n &&
        (std::abs(x[1]) > cfg.angle_limit_rad || std::abs(x[1] + x[2]) > cfg.angle_limit_rad)) {
      run.fell = true;
      run.why = "fell";
      break;
    }
    const Measurement m = plant.Read();
    Reading r{Counts(ref.run.controller, m.positions), true, m.t_s};
    run.readings.push_back(r);
    run.states.push_back(x);
    plant.Write(control(r, k));
    plant.Advance(ts);
  }
  return run;
}

/// The C++ Controller and Supervisor as the loop runs them (StepPeriod),
/// armed from the first period, on counts.
struct CppController {
  Controller controller;
  Supervisor supervisor;
  explicit CppController(const rt::RunnerConfig& run)
      : controller(run.controller), supervisor(run.limits) {
    supervisor.Arm();
  }
  struct Step {
    ControllerOutput out;
    double u = 0.0;
  };
  Step Do(const Reading& r, long k) {
    Measurement m;
    m.t_s = r.t_s;
    m.positions << r.counts[0], r.counts[1], r.counts[2];
    m.in_counts = true;
    m.healthy = r.healthy;
    if (k == 0) controller.Reset(m);
    Step s;
    s.out = controller.Step(m);
    s.u = supervisor.Update(m, s.out, r.t_s);
    controller.Applied(s.u);  // as StepPeriod: the Kalman filter predicts with it
    return s;
  }
};

/// The recorded runs each controller is checked on: the preset's own run
/// with the C++ controller in the loop (its noise, impulses, saturation),
/// and the same readings with faults laid over them (encoder jumps, a burst
/// of noise, an unhealthy reading) that drive the limits and the supervisor.
inline std::vector<std::vector<Reading>> Sequences(const Reference& ref) {
  std::vector<std::vector<Reading>> all;
  CppController cpp(ref.run);
  // the whole run: fig8's impulses start and end at 2 + 4 n s to its 20 s
  const double duration = ref.scenario.config.duration_s;
  LoopRun run = RunLoop(
      ref, [&](const Reading& r, long k) { return cpp.Do(r, k).u; }, duration);
  // (fig3 and fig7-literal fall, as in the paper: their readings up to the fall)
  all.push_back(run.readings);
  std::mt19937_64 rng(28);
  for (int variant = 0; variant < 3; ++variant) {
    std::vector<Reading> v = run.readings;
    std::uniform_int_distribution<int> noise(-40, 40);
    const std::size_t n = v.size();
    for (std::size_t k = n / 5; k < n; ++k) {
      // every 97th reading a jump of counts on each encoder (saturates the command)
      if (k % 97 == 0) {
        for (int i = 0; i < 3; ++i) v[k].counts[i] += noise(rng) * 5;
      }
      if (variant >= 1) {
        for (int i = 0; i < 3; ++i) v[k].counts[i] += noise(rng);
      }
    }
    if (variant == 2) v[n / 2].healthy = false;  // trips: unhealthy
    all.push_back(std::move(v));
  }
  // and one that walks off: every reading a few counts further (the angle
  // window or the cart's travel trips)
  std::vector<Reading> walk = run.readings;
  for (std::size_t k = walk.size() / 3; k < walk.size(); ++k) {
    const auto d = static_cast<std::int32_t>(k - walk.size() / 3);
    walk[k].counts[0] += 3 * d;
    walk[k].counts[1] += d / 2;
  }
  all.push_back(std::move(walk));
  return all;
}

inline std::uint64_t Bits(double v) { return std::bit_cast<std::uint64_t>(v); }

inline int TripCode(TripReason r) {
  switch (r) {
    case TripReason::kNone:
      return 0;
    case TripReason::kUnhealthy:
      return 1;
    case TripReason::kNonFinite:
      return 2;
    case TripReason::kCartTravel:
      return 3;
    case TripReason::kAngleWindow:
      return 4;
    case TripReason::kCartRate:
      return 5;
    case TripReason::kLinkRate:
      return 6;
    case TripReason::kOperator:
      return 7;
    case TripReason::kTracking:
      return 8;
    default:
      return -1;
  }
}

/// The float code's bound against the C++ double controller on its run
/// (codegen/float_bound.hpp: from the double run alone).
inline std::vector<double> FloatBounds(const Reference& ref,
                                       const std::vector<CppController::Step>& want) {
  std::vector<ControllerOutput> run;
  run.reserve(want.size());
  for (const CppController::Step& s : want) run.push_back(s.out);
  return codegen::FloatBounds(ref.run.controller, run);
}

// ------------------------------------------------------------ the registry

struct Out {
  double u = 0, u_controller = 0;
  std::array<double, 6> e{};
  bool saturated = false, planned = false;
  int mode = 0, trip = 0;
};

struct Instance {
  virtual ~Instance() = default;
  virtual void Reset(const std::int32_t* counts) = 0;
  virtual void Arm() = 0;
  virtual void Stop() = 0;
  virtual Out Step(const std::int32_t* counts, bool healthy) = 0;
};

template <class S, class O, void (*ResetF)(S*, const std::int32_t*), void (*ArmF)(S*),
          void (*StopF)(S*), void (*StepF)(S*, const std::int32_t*, int, O*)>
struct InstanceOf final : Instance {
  S s{};
  void Reset(const std::int32_t* counts) override { ResetF(&s, counts); }
  void Arm() override { ArmF(&s); }
  void Stop() override { StopF(&s); }
  Out Step(const std::int32_t* counts, bool healthy) override {
    O o{};
    StepF(&s, counts, healthy ? 1 : 0, &o);
    Out r;
    r.u = o.u_v;
    r.u_controller = o.u_controller_v;
    for (int i = 0; i < 6; ++i) r.e[i] = o.estimate[i];
    r.saturated = o.saturated != 0;
    r.planned = o.planned != nullptr;
    r.mode = o.mode;
    r.trip = o.trip;
    return r;
  }
};

struct Generated {
  const char* name;
  const char* preset;  // a preset's name or a scenario file
  const char* compiler;
  bool is_double;
  std::function<std::unique_ptr<Instance>()> make;
};

#define CPDIP_GENERATED(P, PRESET, SET)                                                 \
  Generated {                                                                           \
#P, PRESET, SET, sizeof(P##_real) == sizeof(double), [] {                             \
      return std::unique_ptr<Instance>(                                                   \
          new InstanceOf<P##_state, P##_output, &P##_reset, &P##_arm, &P##_stop, &P##_step>); \
    } \
  }

inline const std::vector<Generated>& All() {
  static const std::vector<Generated> all = {CPDIP_GENERATED_LIST};
  return all;
}

inline std::vector<Generated> Select(bool is_double) {
  std::vector<Generated> v;
  for (const Generated& g : All())
    if (g.is_double == is_double) v.push_back(g);
  return v;
}

/// Select's controllers whose estimator is eq 32's filters (every preset;
/// a scenario file by its [estimator])
inline std::vector<Generated> SelectFilters(bool is_double) {
  std::vector<Generated> v;
  for (const Generated& g : Select(is_double)) {
    const std::string p = g.preset;
    if (!p.ends_with(".toml") ||
        LoadScenarioFile(p).config.controller.estimator == EstimatorKind::kFilters) {
      v.push_back(g);
    }
  }
  return v;
}

}  // namespace cpdip::codegen_test
