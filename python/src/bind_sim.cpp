// Scenarios, simulate and batch: the paper's experiments from Python, the
// samples as numpy arrays over the result's own memory.

#include <fmt/format.h>

#include <algorithm>
#include <iostream>
#include <memory>

#include "common.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/docs/simulation.hpp"
#include "cpdip/io/rig_file.hpp"
#include "cpdip/io/scenario_file.hpp"
#include "cpdip/paper/presets.hpp"

namespace cpdip::py {
namespace {

using ScenarioPtr = std::shared_ptr<Scenario>;

bool IsPreset(const std::string& name) {
  const std::vector<std::string> names = PresetNames();
  return std::find(names.begin(), names.end(), name) != names.end();
}

std::string Describe(const pyb::handle& params) {
  if (pyb::isinstance<Rig>(params)) return params.cast<const Rig&>().name;
  return pyb::module_::import("os").attr("fspath")(params).cast<std::string>();
}

}  // namespace

Scenario ToScenario(const pyb::handle& v) {
  if (v.is_none()) return PresetScenario("fig6");
  if (pyb::isinstance<Scenario>(v)) return v.cast<const Scenario&>();
  if (pyb::isinstance<pyb::str>(v) && IsPreset(v.cast<std::string>())) {
    return PresetScenario(v.cast<std::string>());
  }
  if (pyb::isinstance<pyb::str>(v) || pyb::hasattr(v, "__fspath__")) {
    const std::string path = pyb::module_::import("os").attr("fspath")(v).cast<std::string>();
    if (path.find('/') == std::string::npos && path.find('.') == std::string::npos) {
      throw InputError(fmt::format("scenario '{}': not a preset ({}) nor a file's path", path,
                                   fmt::join(PresetNames(), ", ")));
    }
    return LoadScenarioFile(path);
  }
  throw InputError(fmt::format(
      "scenario: expected a preset's name, a scenario file's path or a cpdip.Scenario, got {}",
      TypeName(v)));
}

void Prepare(Scenario& s, const pyb::object& params, const pyb::object& gain, const pyb::object& x0,
             const pyb::object& duration, bool ideal, const pyb::object& seed) {
  ScenarioOverrides o;
  o.gain_name = "gain";
  o.x0_name = "x0";
  o.duration_name = "duration";
  o.ideal_name = "ideal";
  if (!gain.is_none()) o.gain = Gain(ToMatrix(gain, "gain", 1, 6));
  if (!x0.is_none()) o.x0 = ToState(x0, "x0");
  if (!duration.is_none()) o.duration_s = ToFinite(duration, "duration");
  o.ideal = ideal;
  ApplyOverrides(s, o);
  if (!params.is_none()) {
    // the rig's physics, sensors and drive under the scenario's gain
    ReplaceRig(s, ToRig(params));
    s.assumptions.push_back("rig: from params " + Describe(params));
  }
  if (!seed.is_none()) {
    const auto bad = [&] {
      return InputError(fmt::format("seed = {}: expected a whole number from 0 to 2^64 - 1",
                                    pyb::repr(seed).cast<std::string>()));
    };
    if (!pyb::isinstance<pyb::int_>(seed) || pyb::isinstance<pyb::bool_>(seed)) throw bad();
    try {
      s.config.seed = pyb::cast<std::uint64_t>(seed);
    } catch (const pyb::cast_error&) {
      throw bad();
    }
  }
}

namespace {

struct Result {
  docs::ScenarioRun run;
  State x_ref = State::Zero();
};

// a read-only (N, cols) view of the samples' `offset` doubles, kept alive by `owner`
pyb::array SampleView(const pyb::object& owner, std::size_t offset_doubles, pyb::ssize_t cols) {
  const Result& r = owner.cast<const Result&>();
  const std::vector<Sample>& s = r.run.result.trajectory;
  const auto n = static_cast<pyb::ssize_t>(s.size());
  static const Sample kEmpty{};
  const double* base = s.empty() ? reinterpret_cast<const double*>(&kEmpty)
                                 : reinterpret_cast<const double*>(s.data());
  const auto stride = static_cast<pyb::ssize_t>(sizeof(Sample));
  std::vector<pyb::ssize_t> shape = {n}, strides = {stride};
  if (cols > 0) {
    shape.push_back(cols);
    strides.push_back(sizeof(double));
  }
  pyb::array a(pyb::dtype::of<double>(), shape, strides, base + offset_doubles, owner);
  pyb::detail::array_proxy(a.ptr())->flags &= ~pyb::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}

template <class M>
std::size_t OffsetOf(M Sample::*member) {
  static const Sample s{};
  return static_cast<std::size_t>(reinterpret_cast<const char*>(&(s.*member)) -
                                  reinterpret_cast<const char*>(&s)) /
         sizeof(double);
}

}  // namespace

void BindSim(pyb::module_& m) {
  m.def("presets", &PresetNames, "The paper's experiments by name (fig3, fig6, ...)");

  pyb::class_<Scenario, ScenarioPtr>(
      m, "Scenario",
      "An experiment: the rig, the controller (K, x_ref, Ts, limits), the plant's options, "
      "the initial state and the length (docs/scenario-files.md)")
      .def(pyb::init([](const std::string& preset) {
             if (!IsPreset(preset)) {
               throw InputError(fmt::format("preset '{}': expected one of {}", preset,
                                            fmt::join(PresetNames(), ", ")));
             }
             return std::make_shared<Scenario>(PresetScenario(preset));
           }),
           pyb::arg("preset") = "fig6", "A preset scenario (cpdip.presets())")
      .def_static(
          "load",
          [](const pyb::object& path) {
            return std::make_shared<Scenario>(LoadScenarioFile(
                pyb::module_::import("os").attr("fspath")(path).cast<std::string>()));
          },
          pyb::arg("path"), "A scenario file; InputError listing every problem")
      .def_static(
          "parse",
          [](const std::string& text, const std::string& source, const std::string& base_dir) {
            return std::make_shared<Scenario>(ParseScenario(text, source, base_dir));
          },
          pyb::arg("text"), pyb::arg("source") = "<string>", pyb::arg("base_dir") = ".")
      .def(
          "to_toml", [](const Scenario& s, bool commented) { return FormatScenario(s, commented); },
          pyb::arg("commented") = true, "The scenario as a file (`cpdip scenario`)")
      .def_readonly("name", &Scenario::name)
      .def_readonly("assumptions", &Scenario::assumptions)
      .def_property(
          "rig",
          [](const Scenario& s) {
            return Frozen(s.config.rig,
                          "assign a whole rig: r = scenario.rig.copy(), change r, then "
                          "scenario.rig = r");
          },
          [](Scenario& s, const pyb::object& rig) { ReplaceRig(s, ToRig(rig)); },
          "The plant's rig, read-only (assign a Rig or a path to replace it: a swing-up's plan "
          "is made again for it)")
      .def_property(
          "gain",
          [](const Scenario& s) { return ReadOnly(Eigen::MatrixXd(s.config.controller.K)); },
          [](Scenario& s, const pyb::object& k) {
            ScenarioOverrides o;
            o.gain_name = "gain";
            o.gain = Gain(ToMatrix(k, "gain", 1, 6));
            ApplyOverrides(s, o);
          },
          "K, 1x6, V per SI unit: u = -K (x_hat - x_ref); read-only (assign a whole gain: "
          "k = s.gain.copy(); k[0, 1] = ...; s.gain = k)")
      .def_property_readonly(
          "x_ref",
          [](const Scenario& s) { return ReadOnly(Eigen::VectorXd(s.config.controller.x_ref)); },
          "The state the controller holds (6), read-only")
      .def_property(
          "x0", [](const Scenario& s) { return ReadOnly(Eigen::VectorXd(s.config.x0)); },
          [](Scenario& s, const pyb::object& x) {
            ScenarioOverrides o;
            o.x0_name = "x0";
            o.x0 = ToState(x, "x0");
            ApplyOverrides(s, o);
          },
          "The switch-on state [x, th1, th2, xd, th1d, th2d] (m, rad, m/s, rad/s); read-only "
          "(assign a whole state)")
      .def_property(
          "duration", [](const Scenario& s) { return s.config.duration_s; },
          [](Scenario& s, double d) {
            ScenarioOverrides o;
            o.duration_name = "duration";
            o.duration_s = d;
            ApplyOverrides(s, o);
          },
          "The run's length, s")
      .def_property_readonly(
          "period", [](const Scenario& s) { return s.config.controller.period_s; }, "Ts, s")
      .def_property(
          "seed", [](const Scenario& s) { return s.config.seed; },
          [](Scenario& s, std::uint64_t seed) { s.config.seed = seed; },
          "The noise's seed: the same seed, the same run")
      .def_property_readonly(
          "noise_variance",
          [](const Scenario& s) { return ReadOnly(Eigen::VectorXd(s.config.noise_variance)); },
          "The measurement noise's variance, m^2, rad^2, rad^2")
      .def_property_readonly(
          "swingup", [](const Scenario& s) { return s.config.controller.tracking != nullptr; },
          "Whether the scenario swings up from hanging along a plan")
      .def("copy", [](const Scenario& s) { return std::make_shared<Scenario>(s); })
      .def("__copy__", [](const Scenario& s) { return std::make_shared<Scenario>(s); })
      .def("__deepcopy__",
           [](const Scenario& s, const pyb::object&) { return std::make_shared<Scenario>(s); })
      .def("__repr__", [](const Scenario& s) {
        return fmt::format("cpdip.Scenario(name={:?}, duration={} s)", s.name, s.config.duration_s);
      });

  pyb::class_<Result>(m, "SimulationResult",
                      "A simulated run: the samples (one per period) as read-only numpy views "
                      "of the result's memory, and the program's summary")
      .def_property_readonly(
          "t", [](const pyb::object& self) { return SampleView(self, OffsetOf(&Sample::t), 0); },
          "(N,) the period's time, s")
      .def_property_readonly(
          "state",
          [](const pyb::object& self) { return SampleView(self, OffsetOf(&Sample::x), 6); },
          "(N, 6) the true state [x, th1, th2, xd, th1d, th2d] at t, m, rad, m/s, rad/s")
      .def_property_readonly(
          "estimate",
          [](const pyb::object& self) { return SampleView(self, OffsetOf(&Sample::estimated), 6); },
          "(N, 6) the controller's estimate of the state at t (eq 32's filters)")
      .def_property_readonly(
          "measured",
          [](const pyb::object& self) { return SampleView(self, OffsetOf(&Sample::measured), 3); },
          "(N, 3) what the encoders read at t: x (m), th1, th2 (rad)")
      .def_property_readonly(
          "u", [](const pyb::object& self) { return SampleView(self, OffsetOf(&Sample::u), 0); },
          "(N,) the command written from t, V")
      .def_property_readonly(
          "summary", [](const Result& r) { return FromJson(r.run.summary); },
          "`cpdip simulate --json`'s summary as a dict")
      .def_property_readonly("fell", [](const Result& r) { return r.run.result.fell; })
      .def_property_readonly("caught", [](const Result& r) { return !r.run.result.fell; })
      .def_property_readonly(
          "final_state",
          [](const Result& r) { return ReadOnly(Eigen::VectorXd(r.run.result.final_state)); },
          "The true state at the last sample (6), read-only")
      .def("__len__", [](const Result& r) { return r.run.result.trajectory.size(); })
      .def("__repr__", [](const Result& r) {
        return fmt::format("cpdip.SimulationResult({} samples, {})", r.run.result.trajectory.size(),
                           r.run.result.fell ? "fell" : "caught");
      });

  m.def(
      "simulate",
      [](const pyb::object& scenario, const pyb::object& params, const pyb::object& gain,
         const pyb::object& x0, const pyb::object& duration, bool ideal, const pyb::object& seed,
         bool record) {
        Scenario s = ToScenario(scenario);
        Prepare(s, params, gain, x0, duration, ideal, seed);
        s.config.record = record;
        auto r = std::make_unique<Result>();
        {
          pyb::gil_scoped_release release;
          r->run = docs::SimulateScenario(s);
        }
        return r;
      },
      pyb::arg("scenario") = "fig6", pyb::kw_only(), pyb::arg("params") = pyb::none(),
      pyb::arg("gain") = pyb::none(), pyb::arg("x0") = pyb::none(),
      pyb::arg("duration") = pyb::none(), pyb::arg("ideal") = false, pyb::arg("seed") = pyb::none(),
      pyb::arg("record") = true,
      "Simulates an experiment as `cpdip simulate` does: a preset's name (cpdip.presets()), a "
      "scenario file's path or a cpdip.Scenario; params: a rig (Rig or path) under the "
      "scenario's gain; gain: K (6); x0: the switch-on state (6); duration: s; ideal: exact "
      "full-state feedback; seed: the noise's. Returns a SimulationResult.");

  m.def(
      "batch",
      [](const pyb::object& scenario, const pyb::object& th1, const pyb::object& th2,
         const pyb::object& gains, const pyb::object& params, const pyb::object& duration,
         int threads, bool ideal, const pyb::object& progress) {
        docs::BatchRequest rq;
        rq.scenario = ToScenario(scenario);
        Prepare(rq.scenario, params, pyb::none(), pyb::none(), duration, ideal, pyb::none());
        const Eigen::MatrixXd a = ToMatrix(th1, "th1", -1, 1), b = ToMatrix(th2, "th2", -1, 1);
        rq.th1.assign(a.data(), a.data() + a.rows());
        rq.th2.assign(b.data(), b.data() + b.rows());
        if (!gains.is_none()) {
          const Eigen::MatrixXd g = ToMatrix(gains, "gains", -1, 6);
          for (Eigen::Index i = 0; i < g.rows(); ++i) rq.gains.push_back(g.row(i));
        }
        if (threads < 0 || threads > 1024) {
          throw InputError(fmt::format("threads = {}: expected 0 (all cores) to 1024", threads));
        }
        rq.threads = threads;
        rq.gains_name = "gains";
        std::atomic<bool> stop{false};
        ProgressArg shown(progress, "batch", docs::BatchConfigs(rq).size());
        BatchControl control;
        control.stop = &stop;
        control.progress = shown.Counter();
        docs::BatchAnswer answer;
        const bool interrupted = RunInterruptible([&] { answer = docs::RunBatch(rq, control); },
                                                  &stop, [&] { shown.Show(); });
        shown.Finish();
        const auto kept = static_cast<pyb::ssize_t>(answer.gain_index.size());
        pyb::array_t<long> gain_index(kept);
        pyb::array_t<double> th1_0(kept), th2_0(kept);
        pyb::array_t<bool> fell(kept);
        for (pyb::ssize_t i = 0; i < kept; ++i) {
          const auto k = static_cast<std::size_t>(i);
          gain_index.mutable_data()[i] = answer.gain_index[k];
          th1_0.mutable_data()[i] = answer.th1_0[k];
          th2_0.mutable_data()[i] = answer.th2_0[k];
          fell.mutable_data()[i] = answer.fell[k];
        }
        if (interrupted || answer.skipped > 0) {
          std::cerr << fmt::format(
              "cpdip: stopped: {} of {} runs were not run; the result is partial\n", answer.skipped,
              answer.total);
        }
        pyb::dict out;
        out["runs"] = FromJson(answer.runs);
        out["count"] = kept;
        out["fell"] = answer.fell_count;
        out["partial"] = answer.skipped > 0;
        out["skipped"] = answer.skipped;
        pyb::dict arrays;
        arrays["gain_index"] = gain_index;
        arrays["th1_0"] = th1_0;
        arrays["th2_0"] = th2_0;
        arrays["fell"] = fell;
        out["arrays"] = arrays;
        return out;
      },
      pyb::arg("scenario") = "fig6", pyb::kw_only(),
      pyb::arg("th1") = std::vector<double>{-0.1, -0.05, 0.0, 0.05, 0.1},
      pyb::arg("th2") = std::vector<double>{-0.1, -0.05, 0.0, 0.05, 0.1},
      pyb::arg("gains") = pyb::none(), pyb::arg("params") = pyb::none(),
      pyb::arg("duration") = pyb::none(), pyb::arg("threads") = 0, pyb::arg("ideal") = false,
      pyb::arg("progress") = pyb::none(),
      "A grid of initial angles th1 x th2 (rad; default 5 from -0.1 to 0.1 each) for each gain "
      "(rows of K, default the scenario's), on all cores (threads 0) with the GIL released, "
      "as `cpdip batch --json`. Ctrl-C stops it and returns the runs done (partial = True). "
      "progress: True for a line on stderr, or a callable(done, total).");
}

}  // namespace cpdip::py
