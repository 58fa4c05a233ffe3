// The environment's core (cpdip.env, python/cpdip/env.py): N simulated rigs
// stepped one period at a time under commands from Python, in lockstep on
// the batch's SIMD lanes (SimulatedPlant::AdvanceLockstep, bit for bit each
// plant's own Advance), with the rig's signal chain optional: the encoders,
// the measurement noise and eq 32's filters (the controller's estimator).

#include <fmt/format.h>

#include <algorithm>
#include <memory>
#include <numbers>
#include <optional>
#include <string>

#include "common.hpp"
#include "cpdip/control/controller.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/io/scenario_file.hpp"
#include "cpdip/plant/simulated_plant.hpp"
#include "cpdip/sim/simulator.hpp"

namespace cpdip::py {

namespace {

class Plants {
 public:
  Plants(const Scenario& s, int n, bool signal_chain, bool lockstep)
      : n_(n), signal_chain_(signal_chain), period_(s.config.controller.period_s) {
    if (n < 1 || n > 1 << 20) throw InputError(fmt::format("num_envs = {}: expected 1 to 2^20", n));
    SimulationConfig c = s.config;
    c.controller.tracking.reset();
    c.controller.K = Gain::Zero();
    params_ = EffectivePlantParams(c);
    if (!signal_chain) params_.noise_variance.setZero();
    params_.Validate();
    estimator_params_ = EffectiveControllerParams(c);
    estimator_params_.max_voltage_v = std::numeric_limits<double>::infinity();
    estimator_params_.max_slew_v_per_s = std::numeric_limits<double>::infinity();
    estimator_params_.test_signal = TestSignal{};
    max_voltage_ = s.config.controller.max_voltage_v.value_or(s.config.rig.actuator.max_voltage_v);
    rail_ = EffectiveRailLimit(s.config);
    angle_limit_ = s.config.angle_limit_rad;
    rig_ = s.config.rig;
    verdict_ = c;  // the simulator's fall verdict, at the environment's angle limit
    // the SIMD lanes when asked and the plant can (a force-mode drive, RK4)
    lockstep_ = lockstep && params_.ConstantForceRk4();
    plants_.resize(static_cast<std::size_t>(n));
    estimators_.resize(static_cast<std::size_t>(n));
    groups_.resize(static_cast<std::size_t>((n + SimulatedPlant::kLockstepLanes - 1) /
                                            SimulatedPlant::kLockstepLanes));
    for (auto& g : groups_) g = std::make_unique<SimulatedPlant::LockstepGroup>();
    obs_.resize(static_cast<std::size_t>(n) * 6, 0.0);
    for (int i = 0; i < n; ++i) Reset(i, State::Zero(), 1);
  }

  int size() const { return n_; }
  double period() const { return period_; }
  double max_voltage() const { return max_voltage_; }
  bool lockstep() const { return lockstep_; }
  double rail() const { return rail_; }
  double angle_limit() const { return angle_limit_; }
  const Rig& rig() const { return rig_; }

  void Reset(int i, const State& x0, std::uint64_t seed) {
    SimulatedPlantParams p = params_;
    p.seed = seed;
    auto& plant = plants_[static_cast<std::size_t>(i)];
    plant = std::make_unique<SimulatedPlant>(p, x0);
    auto& est = estimators_[static_cast<std::size_t>(i)];
    if (!est) est = std::make_unique<Controller>(estimator_params_);
    const Measurement m = plant->Read();
    est->Reset(m);
    Observe(i, m);
  }

  // one period under the commands u (V, clipped to the drive's limit)
  void Step(const double* u) {
    for (int i = 0; i < n_; ++i) {
      const double v = std::clamp(u[i], -max_voltage_, max_voltage_);
      plants_[static_cast<std::size_t>(i)]->Write(v);
      // what the plant got: a Kalman estimator's next prediction (as StepPeriod)
      if (auto& est = estimators_[static_cast<std::size_t>(i)]) est->Applied(v);
    }
    if (lockstep_) {
      std::array<SimulatedPlant*, SimulatedPlant::kLockstepLanes> lane{};
      for (int g = 0; g * SimulatedPlant::kLockstepLanes < n_; ++g) {
        const int first = g * SimulatedPlant::kLockstepLanes;
        const int count = std::min(SimulatedPlant::kLockstepLanes, n_ - first);
        for (int k = 0; k < count; ++k)
          lane[static_cast<std::size_t>(k)] = plants_[static_cast<std::size_t>(first + k)].get();
        SimulatedPlant::AdvanceLockstep(
            std::span<SimulatedPlant* const>(lane.data(), static_cast<std::size_t>(count)), period_,
            *groups_[static_cast<std::size_t>(g)]);
      }
    } else {
      for (auto& p : plants_) p->Advance(period_);
    }
    for (int i = 0; i < n_; ++i) Observe(i, plants_[static_cast<std::size_t>(i)]->Read());
  }

  // the fall angle of the verdict, rad (the environment's angle_limit)
  void set_angle_limit(double rad) {
    if (!(rad > 0.0) || !(rad <= std::numbers::pi)) {
      throw InputError(fmt::format("angle_limit = {}: expected 0 < angle_limit <= pi rad", rad));
    }
    verdict_.angle_limit_rad = rad;
  }
  // the simulator's verdict on rig i's true state: why its run ends, or empty
  std::optional<std::string> Verdict(int i) const {
    const SimulatedPlant& p = *plants_[static_cast<std::size_t>(i)];
    return FallVerdict(verdict_, p.state(), p.left_domain(), false);
  }

  const State& state(int i) const { return plants_[static_cast<std::size_t>(i)]->state(); }
  const double* observation() const { return obs_.data(); }
  double time(int i) const { return plants_[static_cast<std::size_t>(i)]->time(); }

 private:
  void Observe(int i, const Measurement& m) {
    double* o = obs_.data() + 6 * i;
    if (signal_chain_) {
      const State e = estimators_[static_cast<std::size_t>(i)]->Step(m).estimate;
      std::copy(e.data(), e.data() + 6, o);
    } else {
      const State& x = plants_[static_cast<std::size_t>(i)]->state();
      std::copy(x.data(), x.data() + 6, o);
    }
  }

  int n_;
  bool signal_chain_;
  double period_;
  double max_voltage_ = 10.0;
  double rail_ = 0.5, angle_limit_ = 0.5;
  Rig rig_;
  SimulationConfig verdict_;
  bool lockstep_ = false;
  SimulatedPlantParams params_;
  ControllerParams estimator_params_;
  std::vector<std::unique_ptr<SimulatedPlant>> plants_;
  std::vector<std::unique_ptr<Controller>> estimators_;
  std::vector<std::unique_ptr<SimulatedPlant::LockstepGroup>> groups_;
  std::vector<double> obs_;
};

}  // namespace

void BindEnv(pyb::module_& m) {
  pyb::class_<Plants>(m, "_Plants",
                      "N simulated rigs stepped one period at a time (cpdip.env's core)")
      .def(pyb::init([](const pyb::object& scenario, int n, bool signal_chain, bool lockstep) {
             return std::make_unique<Plants>(ToScenario(scenario), n, signal_chain, lockstep);
           }),
           pyb::arg("scenario"), pyb::arg("num_envs"), pyb::arg("signal_chain"),
           pyb::arg("lockstep") = true)
      .def_property_readonly("num_envs", &Plants::size)
      .def_property_readonly("period", &Plants::period)
      .def_property_readonly("max_voltage", &Plants::max_voltage)
      .def_property_readonly("lockstep", &Plants::lockstep)
      .def_property_readonly("rail", &Plants::rail,
                             "the cart's travel limit, m (off the rail: fallen)")
      .def_property_readonly("angle_limit", &Plants::angle_limit, "the scenario's fall angle, rad")
      .def("set_angle_limit", &Plants::set_angle_limit, pyb::arg("rad"),
           "the fall angle of verdict(), rad")
      .def(
          "verdict",
          [](const Plants& p) {
            // (N,) bool, and the reasons of the rigs that fell only: a step
            // of many rigs builds no string for those that go on
            pyb::array_t<bool> fell(p.size());
            pyb::dict reasons;
            for (int i = 0; i < p.size(); ++i) {
              const std::optional<std::string> v = p.Verdict(i);
              fell.mutable_data()[i] = v.has_value();
              if (v) reasons[pyb::int_(i)] = *v;
            }
            return pyb::make_tuple(fell, reasons);
          },
          "The simulator's fall verdict on each rig's true state (cpdip's FallVerdict): "
          "(fell (N,) bool, {i: why rig i's run ends} for those that fell)")
      .def_property_readonly("rig",
                             [](const Plants& p) {
                               return Frozen(p.rig(),
                                             "make the environment again from a scenario with "
                                             "the rig changed (Scenario.rig = r)");
                             })
      .def(
          "reset",
          [](Plants& p, int i, const pyb::object& x0, std::uint64_t seed) {
            if (i < 0 || i >= p.size())
              throw InputError(fmt::format("env index {} out of range", i));
            p.Reset(i, ToState(x0, "x0"), seed);
          },
          pyb::arg("i"), pyb::arg("x0"), pyb::arg("seed"))
      .def(
          "step",
          [](Plants& p,
             const pyb::array_t<double, pyb::array::c_style | pyb::array::forcecast>& u) {
            if (u.ndim() != 1 || u.shape(0) != p.size()) {
              throw InputError(fmt::format("action: expected {} commands (V), got shape {}",
                                           p.size(), u.ndim() == 1 ? u.shape(0) : -1));
            }
            for (pyb::ssize_t i = 0; i < u.shape(0); ++i) {
              if (!std::isfinite(u.data()[i])) {
                throw InputError(
                    fmt::format("action[{}] = {}: expected a finite command, V", i, u.data()[i]));
              }
            }
            pyb::gil_scoped_release release;
            p.Step(u.data());
          },
          pyb::arg("u"))
      .def("observation",
           [](const Plants& p) {
             pyb::array_t<double> out({static_cast<pyb::ssize_t>(p.size()), pyb::ssize_t{6}});
             std::copy(p.observation(), p.observation() + 6 * p.size(), out.mutable_data());
             return out;
           })
      .def("states", [](const Plants& p) {
        pyb::array_t<double> out({static_cast<pyb::ssize_t>(p.size()), pyb::ssize_t{6}});
        for (int i = 0; i < p.size(); ++i) {
          std::copy(p.state(i).data(), p.state(i).data() + 6, out.mutable_data() + 6 * i);
        }
        return out;
      });
}

}  // namespace cpdip::py
