// cpdip run | plant serve | rt-check: the controller in real time.

#include <fmt/format.h>
#include <signal.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <iostream>
#include <limits>
#include <memory>
#include <sstream>
#include <thread>

#include "cli_util.hpp"
#include "commands.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/core/units.hpp"
#include "cpdip/docs/run.hpp"
#include "cpdip/io/rig_file.hpp"
#include "cpdip/io/scenario_file.hpp"
#include "cpdip/runtime/log.hpp"
#include "cpdip/runtime/plant_server.hpp"
#include "cpdip/runtime/runner.hpp"
#include "cpdip/runtime/serial.hpp"
#include "cpdip/runtime/udp.hpp"
#include "live_view.hpp"

namespace cpdip::cli {
namespace {

// set by SIGINT and SIGTERM; lock-free, so a handler may store to it
std::atomic<bool> g_stop{false};
static_assert(std::atomic<bool>::is_always_lock_free);

extern "C" void OnStopSignal(int) { g_stop.store(true, std::memory_order_relaxed); }

void InstallStopHandlers() {
  g_stop.store(false);
  struct sigaction sa {};
  sa.sa_handler = OnStopSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

// ---------------------------------------------------------------- run

// `cpdip run` against a network plant that never sent one valid measurement
// (main.cpp's list of exit codes)
constexpr int kPlantSilentExit = 7;

struct RunOptions {
  LiveRequest live;
  std::string scenario, preset, params, plant = "sim", log, arm, estimator;
  double duration_s = 0.0;  // the scenario's unless given
  double arm_window_deg = 5.0;
  int max_overruns = 20, silence_limit = 20, priority = 80, cpu = -1;
  bool json = false, no_rt = false, rearm = false;
};

void RunRun(const RunOptions& o, const CLI::App& app) {
  docs::RunRequest rq;
  // the rig file's physics, sensors and drive under the scenario's gain
  rq.scenario = ResolveScenario(o.scenario, o.preset, "", "", o.duration_s,
                                app.count("--duration") > 0, false, o.estimator, o.params);
  if (!o.params.empty()) {
    rq.scenario.assumptions.push_back("rig: from --params " + o.params);
  }
  rq.plant = o.plant;
  rq.log = o.log;
  rq.arm = o.arm;
  rq.arm_window_deg = o.arm_window_deg;
  rq.max_overruns = o.max_overruns;
  rq.silence_limit = o.silence_limit;
  rq.realtime = docs::RealtimeRequestFor(o.no_rt, o.priority, o.cpu);
  rq.program = VersionText();
  rq.rearm = o.rearm;
  // the live view before real time (its thread then moves off the loop's core)
  InstallStopHandlers();
  std::unique_ptr<live::Server> server;
  if (o.live.on(app)) {
    ValidateSimulation(rq.scenario.config);
    const rt::RunnerConfig cfg = docs::RunnerConfigFor(rq.scenario.config);
    server = StartLive(
        o.live, fmt::format("run {} ({})", rq.scenario.name, o.plant), rq.scenario.config.rig,
        EffectiveRailLimit(rq.scenario.config), cfg.controller.period_s, true, &g_stop,
        rq.scenario.config.controller.tracking != nullptr, [&rq](const std::string& token) {
          rq.tuner = docs::MakeTuner(rq.scenario, token);
          return rq.tuner;
        });
  }
  docs::RunOutcome out = docs::RunRealtime(
      rq, &g_stop, server.get(),
      [](const std::string& note) { std::cerr << "cpdip run: " << note << '\n'
                                              << std::flush; },
      [&server](const std::vector<int>& cpus) {
        if (server) server->PinTo(cpus);
      });
  nlohmann::json& j = out.doc;
  const rt::RunnerResult& r = out.result;
  if (server) {
    server->Close(1.0);
    if (server->stop_requested() && r.stopped_by == rt::StoppedBy::kSignal)
      j["stopped_by"] = "page";
    j["live"] = LiveJson(*server);
  }
  if (o.json) {
    EmitJson(j);
  } else {
    std::cout << docs::RunText(j);
  }
  if (!j["plant_answered"].get<bool>()) throw ExitStatus{kPlantSilentExit};
  if (r.stopped_by == rt::StoppedBy::kTrip) throw ExitStatus{5};
}

// ---------------------------------------------------------------- plant serve

struct ServeOptions {
  std::string params, scenario, preset, listen = "127.0.0.1:9000", serial;
  long baud = rt::SerialLine::kDefaultBaud;
  double loss = 0, delay_ms = 0, jitter_ms = 0, duplicate = 0, duration_s = 0;
  double freeze_at = -1, jump_at = -1, crash_at = -1;
  int jump_counts = 100, watchdog = 20, priority = 70, cpu = -1;
  std::uint64_t seed = 1;
  bool json = false, no_rt = false;
};

void RunServe(const ServeOptions& o) {
  // a plant needs the start, not the controller's plan: a preset's swing-up
  // is not planned (a scenario file's is, as it is read)
  Scenario s = o.scenario.empty()
                   ? PresetScenario(o.preset.empty() ? "fig6" : o.preset, LoadRigOption(o.params),
                                    /*plan=*/false)
                   : ResolveScenario(o.scenario, o.preset, "", "", 0.0, false, false);
  if (!o.params.empty()) s.config.rig = LoadRigOption(o.params);
  ValidateSimulation(s.config);
  rt::PlantServerConfig cfg;
  cfg.plant = EffectivePlantParams(s.config);
  cfg.plant.ideal = false;
  cfg.x0 = s.config.x0;
  cfg.period_s = s.config.controller.period_s;
  if (!o.serial.empty()) {
    rt::SerialLine line;
    line.path = o.serial;
    line.baud = o.baud;
    line.text = fmt::format("--serial {} --baud {}", o.serial, o.baud);
    rt::CheckSerialLine(line, cfg.period_s, "plant serve");
    cfg.serial = line;
  } else {
    cfg.listen = rt::ParseEndpoint(o.listen, "--listen");
  }
  cfg.duration_s = o.duration_s;
  cfg.watchdog_periods = o.watchdog;
  cfg.faults.loss = o.loss;
  cfg.faults.delay_s = o.delay_ms * 1e-3;
  cfg.faults.jitter_s = o.jitter_ms * 1e-3;
  cfg.faults.duplicate = o.duplicate;
  cfg.faults.freeze_at_s = o.freeze_at;
  cfg.faults.jump_at_s = o.jump_at;
  cfg.faults.jump_counts = o.jump_counts;
  cfg.faults.crash_at_s = o.crash_at;
  cfg.faults.seed = o.seed;
  // the first core by default: a runner on the same machine takes the last
  const std::vector<int> cpus = rt::AllowedCpus();
  cfg.realtime = docs::RealtimeRequestFor(o.no_rt, o.priority,
                                          o.cpu == -1 && !cpus.empty() ? cpus.front() : o.cpu);
  InstallStopHandlers();
  rt::PlantServerResult r;
  rt::ServePlant(cfg, &g_stop, r, [&](std::uint16_t port) {
    if (cfg.serial) {
      std::cerr << fmt::format("cpdip plant serve: on {} at {} baud\n", cfg.serial->path,
                               cfg.serial->baud)
                << std::flush;
    } else {
      std::cerr << fmt::format("cpdip plant serve: listening on {} port {}\n", o.listen, port)
                << std::flush;
    }
  });
  nlohmann::json j;
  j["periods"] = r.periods;
  j["skipped"] = r.skipped;
  j["port"] = r.port;
  j["commands"] = {
      {"received", r.commands.received},   {"applied", r.commands.applied},
      {"late", r.commands.late},           {"held", r.commands.held},
      {"rejected", r.commands.rejected},   {"dropped", r.commands.dropped},
      {"truncated", r.commands.truncated}, {"receive_failed", r.commands.receive_failed}};
  j["link"] = cfg.serial ? nlohmann::json{{"serial", cfg.serial->path},
                                          {"baud", cfg.serial->baud},
                                          {"framing_errors", r.framing_errors},
                                          {"link_failures", r.link_failures}}
                         : nlohmann::json{{"udp", o.listen}};
  j["measurements"] = {{"sent", r.measurements.sent},
                       {"dropped", r.measurements.dropped},
                       {"duplicated", r.measurements.duplicated},
                       {"send_failed", r.measurements.send_failed}};
  const auto opt = [](const std::optional<double>& v) {
    return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
  };
  j["armed_at_s"] = opt(r.first_armed_at_s);
  j["watchdog"] = {
      {"trips", r.watchdog_trips},
      {"at_s", opt(r.watchdog_at_s)},
      {"last_command_at_s", opt(r.watchdog_last_command_at_s)},
      {"last_trip", r.watchdog_latest_at_s ? nlohmann::json{{"at_s", *r.watchdog_latest_at_s},
                                                            {"last_command_at_s",
                                                             *r.watchdog_latest_last_command_at_s}}
                                           : nlohmann::json(nullptr)},
      {"periods", cfg.watchdog_periods}};
  j["crashed_at_s"] = opt(r.crashed_at_s);
  j["ranges"] = {{"x_mm", RangeJson(r.x_m, 1e3)},
                 {"th1_deg", RangeJson(r.th1_rad, kDegPerRad)},
                 {"th2_deg", RangeJson(r.th2_rad, kDegPerRad)},
                 {"u_v", RangeJson(r.u_v, 1.0)}};
  j["realtime"] = RealtimeJson(r.realtime);
  if (o.json) {
    EmitJson(j);
  } else {
    std::cout << fmt::format(
        "cpdip plant serve: {} periods; commands received {}, applied {}, rejected {}; "
        "measurements sent {}; watchdog trips {}\n",
        r.periods, r.commands.received, r.commands.applied, r.commands.rejected,
        r.measurements.sent, r.watchdog_trips);
  }
}

// ---------------------------------------------------------------- rt-check

struct RtCheckOptions {
  double seconds = 5.0;
  int priority = 80, cpu = -1;
  bool json = false;
};

// cyclictest's histogram (-h) as {latency us, count} rows, and its max
std::optional<nlohmann::json> Cyclictest(double seconds, int priority, int cpu) {
  if (std::system("command -v cyclictest >/dev/null 2>&1") != 0) return std::nullopt;
  const std::string cmd = fmt::format("cyclictest -q -m -t1 -p{} -i1000 -h2000 -D{} {} 2>/dev/null",
                                      priority, std::max(1, static_cast<int>(std::lround(seconds))),
                                      cpu >= 0 ? fmt::format("-a{}", cpu) : "");
  FILE* f = ::popen(cmd.c_str(), "r");
  if (f == nullptr) return std::nullopt;
  std::string text;
  char buf[4096];
  while (std::fgets(buf, sizeof(buf), f) != nullptr) text += buf;
  if (::pclose(f) != 0) return std::nullopt;
  std::istringstream in(text);
  std::string line;
  std::vector<std::pair<long, std::uint64_t>> rows;
  long max_us = -1;
  std::uint64_t total = 0;
  while (std::getline(in, line)) {
    if (line.starts_with("# Max Latencies:")) {
      max_us = std::strtol(line.c_str() + 16, nullptr, 10);
    } else if (!line.empty() && line[0] != '#') {
      long us = 0;
      unsigned long long count = 0;
      if (std::sscanf(line.c_str(), "%ld %llu", &us, &count) == 2 && count > 0) {
        rows.emplace_back(us, count);
        total += count;
      }
    }
  }
  if (total == 0) return std::nullopt;
  const auto quantile = [&](double q) {
    const auto rank = static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(total)));
    std::uint64_t seen = 0;
    for (const auto& [us, count] : rows) {
      seen += count;
      if (seen >= rank) return static_cast<double>(us);
    }
    return static_cast<double>(rows.back().first);
  };
  return nlohmann::json{{"p50_us", quantile(0.5)},
                        {"p99_us", quantile(0.99)},
                        {"max_us", max_us >= 0 ? static_cast<double>(max_us)
                                               : static_cast<double>(rows.back().first)}};
}

void RunRtCheck(const RtCheckOptions& o) {
  if (!(o.seconds >= 0.5 && o.seconds <= 3600)) {
    throw InputError(fmt::format("--seconds {}: expected 0.5 to 3600", o.seconds));
  }
  const rt::RealtimeRequest request = docs::RealtimeRequestFor(false, o.priority, o.cpu);
  const rt::RealtimeStatus rts = rt::ApplyRealtime(request);
  // 1. the timer alone, as cyclictest measures it: absolute 1 ms sleeps
  rt::Histogram timer;
  const std::int64_t period = 1'000'000;
  const auto n = static_cast<std::int64_t>(std::llround(o.seconds * 1e3));
  const std::int64_t t0 = rt::NowNs() + period;
  for (std::int64_t k = 0; k < n; ++k) {
    const std::int64_t deadline = t0 + k * period;
    rt::SleepUntilNs(deadline);
    timer.Add(rt::NowNs() - deadline);
  }
  // 2. cyclictest, when installed, on the same core
  const std::optional<nlohmann::json> ct = Cyclictest(o.seconds, o.priority, rts.cpu);
  // 3. the loop against the simulated rig (fig6), no log
  const Scenario s = PresetScenario("fig6");
  rt::RunnerConfig cfg = RunnerConfigFor(s.config);
  cfg.duration_s = o.seconds;
  // a measurement of the machine: late periods are what it measures, not a
  // reason to stop (they are counted, and the ones passed over)
  cfg.max_overruns = std::numeric_limits<int>::max();
  rt::SimulatedLoopPlant plant(EffectivePlantParams(s.config), s.config.x0);
  InstallStopHandlers();
  rt::RunnerResult r;
  rt::RunLoop(cfg, plant, nullptr, &g_stop, r);
  const double timer_p99 = Us(timer.QuantileNs(0.99));
  const double loop_p99 = Us(r.latency.QuantileNs(0.99));
  nlohmann::json j;
  j["seconds"] = o.seconds;
  j["timer"] = {
      {"p50_us", Us(timer.QuantileNs(0.5))}, {"p99_us", timer_p99}, {"max_us", Us(timer.max_ns())}};
  j["cyclictest"] = ct ? *ct : nlohmann::json(nullptr);
  j["loop"] = {{"latency_us", LatencyJson(r.latency, false)},
               {"compute_us", LatencyJson(r.compute, false)},
               {"overruns", r.overruns},
               {"skipped", r.skipped},
               {"stopped_by", rt::ToString(r.stopped_by)}};
  j["ratio_p99"] = timer_p99 > 0.0 ? nlohmann::json(loop_p99 / timer_p99) : nlohmann::json(nullptr);
  j["realtime"] = RealtimeJson(rts);
  if (o.json) {
    EmitJson(j);
    return;
  }
  std::cout << fmt::format("cpdip rt-check: {} s each\n", o.seconds);
  std::cout << fmt::format(
      "  timer (clock_nanosleep, 1 ms)  p50 {:8.1f} us  p99 {:8.1f} us  max {:8.1f} us\n",
      j["timer"]["p50_us"].get<double>(), timer_p99, j["timer"]["max_us"].get<double>());
  if (ct) {
    std::cout << fmt::format(
        "  cyclictest                     p50 {:8.1f} us  p99 {:8.1f} us  max {:8.1f} us\n",
        (*ct)["p50_us"].get<double>(), (*ct)["p99_us"].get<double>(),
        (*ct)["max_us"].get<double>());
  } else {
    std::cout << "  cyclictest                     not installed (apt-get install rt-tests)\n";
  }
  std::cout << fmt::format(
      "  loop wake-up latency           p50 {:8.1f} us  p99 {:8.1f} us  max {:8.1f} us\n",
      Us(r.latency.QuantileNs(0.5)), loop_p99, Us(r.latency.max_ns()));
  std::cout << fmt::format(
      "  loop compute time              p50 {:8.1f} us  p99 {:8.1f} us  max {:8.1f} us\n",
      Us(r.compute.QuantileNs(0.5)), Us(r.compute.QuantileNs(0.99)), Us(r.compute.max_ns()));
  std::cout << fmt::format(
      "  ratio of p99s (loop / timer): {:.2f} (target <= 1.5); compute p99 "
      "target < 50 us\n",
      timer_p99 > 0 ? loop_p99 / timer_p99 : 0.0);
  std::cout << fmt::format("  real time: SCHED_FIFO {}, memory locked {}, cpu {}\n",
                           rts.sched_fifo ? "yes" : "no", rts.memory_locked ? "yes" : "no",
                           rts.cpu < 0 ? std::string("not pinned") : std::to_string(rts.cpu));
  for (const std::string& note : rts.notes) std::cout << "  note: " << note << '\n';
}

}  // namespace

void AddRunCommands(CLI::App& app) {
  static RunOptions ro;
  CLI::App* r = app.add_subcommand(
      "run",
      "Run the controller in real time (1 kHz) against the simulated rig or a network plant");
  r->add_option("scenario", ro.scenario, "scenario file (TOML); default the fig6 preset");
  r->add_option("--preset", ro.preset, "fig3, fig6 (default), fig7, fig7-literal, fig8, swingup");
  r->add_option("--params", ro.params,
                "rig parameter file (TOML), over the scenario's rig: the simulated rig's "
                "physics, and for any plant the encoders, filters and voltage limit");
  r->add_option("--plant", ro.plant,
                "sim (in process, default), udp://HOST:PORT or serial:PATH[?baud=N]");
  AddEstimatorOption(r, ro.estimator);
  r->add_option("--duration", ro.duration_s, "length of the run, s (default the scenario's)");
  r->add_option("--log", ro.log, "the crash-safe log to write (cpdip log check|recover|export)");
  r->add_option("--arm", ro.arm,
                "immediate (default for sim) or auto (default for udp: armed once the links "
                "stay within the arming window for 100 ms)");
  r->add_option("--arm-window-deg", ro.arm_window_deg, "the arming window around upright, deg (5)");
  r->add_option("--max-overruns", ro.max_overruns, "consecutive late periods that trip (20)");
  r->add_option("--silence-limit", ro.silence_limit,
                "periods a silent plant is bridged by prediction before the trip (20)");
  r->add_option("--priority", ro.priority, "SCHED_FIFO priority, 1..99 (80); 0: SCHED_OTHER");
  r->add_option("--cpu", ro.cpu, "the core to pin the loop to (default the last one)");
  r->add_flag("--no-rt", ro.no_rt, "ask for no SCHED_FIFO, no locked memory, no pinning");
  r->add_flag("--rearm", ro.rearm,
              "a session: after a trip (0 V, latched) the links are put back and the loop arms "
              "again on the last good set of parameters (docs/tuning.md)");
  r->add_flag("--json", ro.json, "the summary as JSON on stdout");
  AddLiveOptions(r, ro.live);
  r->callback([r] { RunRun(ro, *r); });

  static ServeOptions so;
  CLI::App* p = app.add_subcommand("plant", "The plant side of the network protocol");
  p->require_subcommand(1);
  CLI::App* s =
      p->add_subcommand("serve",
                        "Serve the simulated rig at real time over UDP or a serial line (cpdip's "
                        "stand-in for the rig's microcontroller), with faults to inject");
  s->add_option("scenario", so.scenario, "scenario file (TOML): the rig, x0, noise; default fig6");
  s->add_option("--preset", so.preset, "fig3, fig6 (default), fig7, fig7-literal, fig8, swingup");
  s->add_option("--params", so.params, "rig parameter file (TOML), over the scenario's rig");
  s->add_option("--listen", so.listen, "address to bind (default 127.0.0.1:9000; port 0: any)");
  s->add_option("--serial", so.serial,
                "serve on this serial line instead (a UART, USB-CDC, a pty; docs/protocol.md)");
  s->add_option("--baud", so.baud, "the serial line's rate, bits/s (921600)");
  s->add_option("--duration", so.duration_s, "serve this long, s (default 0: until a signal)");
  s->add_option("--loss", so.loss, "drop each datagram, either way, with this probability");
  s->add_option("--delay-ms", so.delay_ms, "delay each measurement by this much, ms");
  s->add_option("--jitter-ms", so.jitter_ms, "plus a uniform random delay up to this, ms");
  s->add_option("--duplicate", so.duplicate, "send a measurement twice with this probability");
  s->add_option("--freeze-at", so.freeze_at, "the encoders stop counting at this time, s");
  s->add_option("--jump-at", so.jump_at, "the link-1 encoder jumps at this time, s");
  s->add_option("--jump-counts", so.jump_counts, "by this many counts (100)");
  s->add_option("--crash-at", so.crash_at, "stop answering at this time, s");
  s->add_option("--watchdog", so.watchdog, "periods without a valid command before 0 V (20)");
  s->add_option("--seed", so.seed, "seed of the fault generator");
  s->add_option("--priority", so.priority, "SCHED_FIFO priority (70); 0: SCHED_OTHER");
  s->add_option("--cpu", so.cpu, "the core to pin to (default the first one)");
  s->add_flag("--no-rt", so.no_rt, "ask for no SCHED_FIFO, no locked memory, no pinning");
  s->add_flag("--json", so.json, "the summary as JSON on stdout");
  s->callback([] { RunServe(so); });

  static RtCheckOptions co;
  CLI::App* c = app.add_subcommand(
      "rt-check", "Measure this machine's timer latency (and cyclictest's), then the loop's");
  c->add_option("--seconds", co.seconds, "length of each measurement, s (5)");
  c->add_option("--priority", co.priority, "SCHED_FIFO priority (80)");
  c->add_option("--cpu", co.cpu, "the core to measure on (default the last one)");
  c->add_flag("--json", co.json, "the figures as JSON on stdout");
  c->callback([] { RunRtCheck(co); });
}

}  // namespace cpdip::cli
