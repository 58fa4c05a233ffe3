#pragma once
// The controller in real time, as both fronts run it (`cpdip run`,
// cpdip.run): the runtime's configuration from a scenario, the run against
// the simulated rig or a network plant with its crash-safe log, and the
// answer as JSON and text (docs/realtime.md).

#include <nlohmann/json.hpp>

#include <atomic>
#include <functional>
#include <string>
#include <vector>

#include "cpdip/io/scenario_file.hpp"
#include "cpdip/runtime/realtime.hpp"
#include "cpdip/runtime/runner.hpp"

namespace cpdip::docs {

/// The loop's configuration for a scenario: its controller and duration, the
/// prediction from its rig, and the supervisor with the rig's real limits
/// where the scenario sets none (cart travel = the rail's limit, angle
/// window = the fall angle; the simulator's defaults are looser, to let its
/// own fall verdict speak first). The arming and overrun options keep their
/// defaults.
rt::RunnerConfig RunnerConfigFor(const SimulationConfig& config);

/// The real-time settings asked for: none (no_rt), or SCHED_FIFO at
/// `priority` (0..99), locked memory and `cpu` (-1: the last allowed core);
/// InputError naming `priority_name`/`cpu_name` otherwise.
rt::RealtimeRequest RealtimeRequestFor(bool no_rt, int priority, int cpu,
                                       const std::string& priority_name = "--priority",
                                       const std::string& cpu_name = "--cpu");

/// nanoseconds as microseconds
double Us(std::int64_t ns);
nlohmann::json RangeJson(const rt::Range& r, double scale);
nlohmann::json RealtimeJson(const rt::RealtimeStatus& s);
nlohmann::json LatencyJson(const rt::Histogram& h, bool p999);
/// "2026-12-21T06:00:00Z"
std::string UtcNow();

/// What a real-time run is asked to do.
struct RunRequest {
  Scenario scenario;          ///< resolved, its rig set
  std::string plant = "sim";  ///< "sim" (in process) or "udp://HOST:PORT"
  std::string log;            ///< the crash-safe log's path ("": none)
  std::string arm;            ///< "immediate", "auto"; "": immediate for sim, auto for udp
  double arm_window_deg = 5.0;
  int max_overruns = 20, silence_limit = 20;
  rt::RealtimeRequest realtime;
  std::string program;  ///< the log header's "program" (the version text)
  /// the names the messages give the options ("--plant" or "plant", ...)
  std::string plant_name = "--plant", arm_name = "--arm";
  /// tuning while it runs (MakeTuner; null: none): its sets reach the loop,
  /// its proposals the log, and the run's JSON says what was tuned
  std::shared_ptr<rt::Tuner> tuner;
  /// a session: re-armed after a trip (RunnerConfig::rearm)
  bool rearm = false;
};

/// The tuner of a run of `scenario` (its rig, controller, supervisor, drive
/// and [tuning]), whose sets need `token`.
std::shared_ptr<rt::Tuner> MakeTuner(const Scenario& scenario, const std::string& token);
/// Parameter values as a JSON object, name: value (a boolean, a number, an
/// array; null where not known).
nlohmann::json ParametersJson(const std::vector<rt::ParameterValue>& values);

/// The run: `cpdip run --json`'s document and the loop's result.
struct RunOutcome {
  nlohmann::json doc;
  rt::RunnerResult result;
};

/// Validates the request (InputError), then runs it on the calling thread:
/// the plant, real time (pinned, SCHED_FIFO, locked memory as asked), the
/// log, the loop until its duration, a trip or `stop`. `tap` (optional)
/// sees every period (the live view); `ready` (optional) is called with the
/// plant's description once it exists ("to HOST from local port P") and
/// `pin` with the cores off the loop's once real time is applied (the live
/// server moves there).
RunOutcome RunRealtime(const RunRequest& request, const std::atomic<bool>* stop,
                       rt::CycleTap* tap = nullptr,
                       const std::function<void(const std::string&)>& ready = {},
                       const std::function<void(const std::vector<int>&)>& pin = {});

/// `cpdip run`'s text of the document.
std::string RunText(const nlohmann::json& doc);

}  // namespace cpdip::docs
