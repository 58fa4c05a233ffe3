// cpdip.run: the controller in real time at the scenario's period against
// the simulated rig or a network plant, as `cpdip run` runs it.

#include <fmt/format.h>

#include <iostream>

#include "common.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/docs/run.hpp"
#include "cpdip_version.hpp"

namespace cpdip::py {

void BindRun(pyb::module_& m) {
  m.def(
      "run",
      [](const pyb::object& scenario, const pyb::object& params, const pyb::object& duration,
         const std::string& plant, const pyb::object& log, const std::string& arm,
         double arm_window, int max_overruns, int silence_limit, bool realtime, int priority,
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
}

}  // namespace cpdip::py
