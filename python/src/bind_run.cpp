// cpdip.run: the controller in real time at the scenario's period against
// the simulated rig or a network plant, as `cpdip run` runs it.

#include <fmt/format.h>

#include <exception>
#include <iostream>
#include <random>
#include <thread>

#include "common.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/docs/run.hpp"
#include "cpdip/sim/simulator.hpp"
#include "cpdip_version.hpp"

namespace cpdip::py {

namespace {

// the request of cpdip.run's and cpdip.start's arguments
docs::RunRequest MakeRequest(const pyb::object& scenario, const pyb::object& params,
                             const pyb::object& duration, const std::string& plant,
                             const pyb::object& log, const std::string& arm, double arm_window,
                             int max_overruns, int silence_limit, bool realtime, int priority,
                             int cpu) {
  docs::RunRequest rq;
  rq.scenario = ToScenario(scenario);
  Prepare(rq.scenario, params, pyb::none(), pyb::none(), duration, false, pyb::none());
  rq.plant = plant;
  rq.plant_name = "plant";
  rq.arm_name = "arm";
  if (!log.is_none()) {
    rq.log = pyb::module_::import("os").attr("fspath")(log).cast<std::string>();
  }
  rq.arm = arm;
  rq.arm_window_deg = arm_window;
  rq.max_overruns = max_overruns;
  rq.silence_limit = silence_limit;
  rq.realtime = docs::RealtimeRequestFor(!realtime, priority, cpu, "priority", "cpu");
  rq.program = "cpdip " CPDIP_VERSION " (revision " CPDIP_REVISION "), Python module";
  return rq;
}

// a value of set()'s dict as an assignment: a bool, a number, or numbers
ParameterAssignment AssignmentOf(const std::string& name, const pyb::handle& v) {
  ParameterAssignment a;
  a.name = name.starts_with("/") ? name : "/cpdip/" + name;
  if (pyb::isinstance<pyb::bool_>(v)) {
    a.boolean = true;
    a.numbers = {v.cast<bool>() ? 1.0 : 0.0};
  } else if (pyb::isinstance<pyb::float_>(v) || pyb::isinstance<pyb::int_>(v)) {
    a.numbers = {v.cast<double>()};
  } else {
    try {
      for (const pyb::handle x : pyb::iter(v)) a.numbers.push_back(x.cast<double>());
    } catch (const std::exception&) {
      throw InputError(
          fmt::format("{}: expected a number, True or False, or a sequence of "
                      "numbers",
                      a.name));
    }
  }
  return a;
}

// a real-time run on a thread of its own, tuned through its handle
class Background {
 public:
  explicit Background(docs::RunRequest rq) : rq_(std::move(rq)) {
    // the handle's own token: only this handle sets
    std::random_device rd;
    for (int i = 0; i < 4; ++i) token_ += fmt::format("{:08x}", rd());
    rq_.tuner = docs::MakeTuner(rq_.scenario, token_);
    thread_ = std::thread([this] {
      try {
        out_ = docs::RunRealtime(rq_, &stop_, nullptr, [](const std::string& note) {
          std::cerr << "cpdip.start: " << note << '\n' << std::flush;
        });
      } catch (...) {
        error_ = std::current_exception();
      }
      done_ = true;
    });
  }
  ~Background() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  pyb::dict Get() const {
    return FromJson(docs::ParametersJson(rq_.tuner->Get())).cast<pyb::dict>();
  }
  pyb::dict Set(const pyb::dict& values) {
    std::vector<ParameterAssignment> set;
    for (const auto& [k, v] : values) set.push_back(AssignmentOf(pyb::str(k), v));
    rt::Tuner::SetResult r;
    {
      pyb::gil_scoped_release release;
      r = rq_.tuner->Set(set, TuningSource::kPython, token_);
    }
    if (!r.outcome.accepted) {
      throw InputError(
          fmt::format("refused ({}): {}", ToString(r.outcome.reason), r.outcome.message));
    }
    return FromJson(docs::ParametersJson(r.values)).cast<pyb::dict>();
  }
  void Stop() { stop_ = true; }
  bool running() const { return !done_; }
  pyb::dict Result() {
    {
      pyb::gil_scoped_release release;
      if (thread_.joinable()) thread_.join();
    }
    if (error_) std::rethrow_exception(error_);
    return FromJson(out_.doc).cast<pyb::dict>();
  }

 private:
  docs::RunRequest rq_;
  std::string token_;
  std::atomic<bool> stop_{false}, done_{false};
  docs::RunOutcome out_;
  std::exception_ptr error_;
  std::thread thread_;
};

}  // namespace

void BindRun(pyb::module_& m) {
  m.def(
      "run",
      [](const pyb::object& scenario, const pyb::object& params, const pyb::object& duration,
         const std::string& plant, const pyb::object& log, const std::string& arm,
         double arm_window, int max_overruns, int silence_limit, bool realtime, int priority,
         int cpu) {
        docs::RunRequest rq = MakeRequest(scenario, params, duration, plant, log, arm, arm_window,
                                          max_overruns, silence_limit, realtime, priority, cpu);
        std::atomic<bool> stop{false};
        docs::RunOutcome out;
        // the loop on a thread of its own (real time pins and raises that
        // thread, not the interpreter's), Ctrl-C its stop
        const bool interrupted = RunInterruptible(
            [&] {
              out = docs::RunRealtime(rq, &stop, nullptr, [](const std::string& note) {
                std::cerr << "cpdip.run: " << note << '\n' << std::flush;
              });
            },
            &stop, [] {});
        pyb::dict doc = FromJson(out.doc).cast<pyb::dict>();
        if (interrupted) doc["stopped_by"] = "KeyboardInterrupt";
        return doc;
      },
      pyb::arg("scenario") = "fig6", pyb::kw_only(), pyb::arg("params") = pyb::none(),
      pyb::arg("duration") = pyb::none(), pyb::arg("plant") = "sim", pyb::arg("log") = pyb::none(),
      pyb::arg("arm") = "", pyb::arg("arm_window") = 5.0, pyb::arg("max_overruns") = 20,
      pyb::arg("silence_limit") = 20, pyb::arg("realtime") = true, pyb::arg("priority") = 80,
      pyb::arg("cpu") = -1,
      "The controller in real time at the scenario's period (1 ms), as `cpdip run --json` (a "
      "dict): plant 'sim' (the simulated rig in process) or 'udp://HOST:PORT' (a rig or `cpdip "
      "plant serve` over docs/protocol.md); duration s (default the scenario's); log: the "
      "crash-safe log's path (cpdip.read_log reads it); arm 'immediate' or 'auto' (at rest "
      "within arm_window deg); realtime: SCHED_FIFO at priority on cpu with locked memory, "
      "where permitted (on a thread of its own; the notes say what was refused). Ctrl-C stops "
      "it (stopped_by 'KeyboardInterrupt') with the document of what ran; a trip ends it with "
      "tripped True; a network plant that never sent one valid measurement leaves "
      "plant_answered False (the program exits 7); a swing-up's 'swingup' says whether it was "
      "caught and balanced.");

  pyb::class_<Background>(m, "RunHandle",
                          "A real-time run in the background (cpdip.start): get() and set() "
                          "its parameters while it runs (docs/tuning.md), stop() it, result() "
                          "its document")
      .def("get", &Background::Get,
           "The parameters in force: {name: value} (docs/tuning.md's names)")
      .def("set", &Background::Set, pyb::arg("values"),
           "Proposes {name: value, ...} as one change, checked as every way in checks it "
           "(names with or without /cpdip/); returns the values in force; a refusal raises "
           "InputError with the reason, nothing applied")
      .def("stop", &Background::Stop, "Asks the loop to stop (0 V), as Ctrl-C does")
      .def_property_readonly("running", &Background::running)
      .def("result", &Background::Result,
           "Waits for the end and gives the run's document, as cpdip.run's");
  m.def(
      "start",
      [](const pyb::object& scenario, const pyb::object& params, const pyb::object& duration,
         const std::string& plant, const pyb::object& log, const std::string& arm,
         double arm_window, int max_overruns, int silence_limit, bool realtime, int priority,
         int cpu, bool rearm) {
        docs::RunRequest rq = MakeRequest(scenario, params, duration, plant, log, arm, arm_window,
                                          max_overruns, silence_limit, realtime, priority, cpu);
        rq.rearm = rearm;
        ValidateSimulation(rq.scenario.config);
        return std::make_unique<Background>(std::move(rq));
      },
      pyb::arg("scenario") = "fig6", pyb::kw_only(), pyb::arg("params") = pyb::none(),
      pyb::arg("duration") = pyb::none(), pyb::arg("plant") = "sim", pyb::arg("log") = pyb::none(),
      pyb::arg("arm") = "", pyb::arg("arm_window") = 5.0, pyb::arg("max_overruns") = 20,
      pyb::arg("silence_limit") = 20, pyb::arg("realtime") = true, pyb::arg("priority") = 80,
      pyb::arg("cpu") = -1, pyb::arg("rearm") = false,
      "cpdip.run in the background: returns a RunHandle at once, whose get() and set() tune the "
      "running loop through the checks of docs/tuning.md, stop() ends it and result() gives "
      "the document; rearm: a session (re-armed after a trip on the last good set)");
}

}  // namespace cpdip::py
