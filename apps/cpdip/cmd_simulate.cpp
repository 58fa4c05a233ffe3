// cpdip simulate | batch: the paper's experiments in software.

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <numbers>
#include <string_view>

#include "cli_util.hpp"
#include "cluster.hpp"
#include "commands.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/docs/simulation.hpp"
#include "cpdip/io/scenario_file.hpp"
#include "cpdip/runtime/realtime.hpp"
#include "live_view.hpp"
#include "plot.hpp"

namespace cpdip::cli {

Scenario ResolveScenario(const std::string& file, const std::string& preset,
                         const std::string& gain, const std::string& x0, double duration,
                         bool duration_given, bool ideal, const std::string& estimator,
                         const std::string& params) {
  if (!file.empty() && !preset.empty()) {
    throw InputError("give a scenario file or --preset, not both");
  }
  // a preset on --params' rig is made for it (a swing-up planned once)
  Scenario s = !file.empty() ? LoadScenarioFile(file)
               : params.empty()
                   ? PresetScenario(preset.empty() ? "fig6" : preset)
                   : PresetScenario(preset.empty() ? "fig6" : preset, LoadRigOption(params));
  if (!file.empty() && !params.empty()) SetRigOption(s, params);
  ScenarioOverrides o;
  if (!gain.empty()) o.gain = Eigen::Map<const Gain>(ParseNumberList("--gain", gain, 6).data());
  if (!x0.empty()) o.x0 = Eigen::Map<const State>(ParseNumberList("--x0", x0, 6).data());
  if (duration_given) o.duration_s = duration;
  o.ideal = ideal;
  if (!estimator.empty()) {
    o.estimator = ParseEstimatorKind(estimator);
    if (!o.estimator) {
      throw InputError(fmt::format(
          "--estimator {}: expected filters (eq 32's, the paper's), kalman or ekf", estimator));
    }
  }
  ApplyOverrides(s, o);
  return s;
}

void AddEstimatorOption(CLI::App* command, std::string& estimator) {
  command->add_option("--estimator", estimator,
                      "the controller's estimator: filters (eq 32's, default), kalman (the "
                      "steady-state Kalman filter), ekf (extended, on the nonlinear model) or "
                      "tvkf (time-varying, along a swing-up's plan), filters-kalman (filters in a "
                      "swing, Kalman from the catch); "
                      "docs/estimation.md");
}

namespace {

struct SimulateOptions {
  std::string params;
  std::string scenario;
  std::string preset;
  std::string gain;
  std::string x0;
  double duration_s = 0.0;
  bool ideal = false;
  std::string out;
  bool json = false;
  LiveRequest live;
  double speed = 1.0;
  std::string estimator;
  std::vector<std::string> param_at;  // PERIOD:NAME=VALUE
  std::vector<std::string> skip_at;   // PERIOD:N
};

// a whole number >= 0 of an option's item, or -1
std::int64_t WholeNumber(std::string_view text) {
  std::int64_t v = -1;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  return ec == std::errc{} && end == text.data() + text.size() && v >= 0 ? v : -1;
}

// `--param-at PERIOD:NAME=VALUE`: a change proposed in that period, as a
// running loop's (several in one period make one set, in order)
void AddScheduledChanges(SimulationConfig& c, const std::vector<std::string>& items) {
  for (const std::string& item : items) {
    const std::size_t colon = item.find(':');
    const std::int64_t period =
        colon == std::string::npos ? -1 : WholeNumber(std::string_view(item).substr(0, colon));
    if (period < 0) {
      throw InputError(fmt::format(
          "--param-at {}: expected PERIOD:NAME=VALUE, PERIOD a whole number of periods >= 0",
          item));
    }
    ParameterAssignment a = ParseAssignment(std::string_view(item).substr(colon + 1));
    if (!c.tuning_changes.empty() && c.tuning_changes.back().period == period) {
      c.tuning_changes.back().set.push_back(std::move(a));
    } else {
      c.tuning_changes.push_back({period, {std::move(a)}});
    }
  }
  std::stable_sort(
      c.tuning_changes.begin(), c.tuning_changes.end(),
      [](const ScheduledTuning& a, const ScheduledTuning& b) { return a.period < b.period; });
}

// `--skip-at PERIOD:N`: a logged run's overrun, N periods passed over after
// PERIOD (its log's cycle numbers jump from PERIOD to PERIOD + N + 1)
void AddPassedOver(SimulationConfig& c, const std::vector<std::string>& items) {
  for (const std::string& item : items) {
    const std::size_t colon = item.find(':');
    const std::string_view text(item);
    const std::int64_t after = colon == std::string::npos ? -1 : WholeNumber(text.substr(0, colon));
    const std::int64_t n = colon == std::string::npos ? -1 : WholeNumber(text.substr(colon + 1));
    if (after < 0 || n < 1) {
      throw InputError(fmt::format(
          "--skip-at {}: expected PERIOD:N, whole numbers, PERIOD >= 0 and N >= 1 (the periods "
          "passed over after PERIOD)",
          item));
    }
    c.passed_over.push_back({after, n});
  }
  std::stable_sort(c.passed_over.begin(), c.passed_over.end(),
                   [](const PassedOver& a, const PassedOver& b) { return a.after < b.after; });
}

// the live view's record of one simulated period
runlog::CycleRecord LiveRecord(const PeriodView& v) {
  runlog::CycleRecord c;
  c.cycle = static_cast<std::uint64_t>(v.k);
  c.t_s = v.t;
  for (int i = 0; i < 3; ++i) c.measured[i] = v.measured[i];
  for (int i = 0; i < 6; ++i) {
    c.estimate[i] = v.estimate[i];
    c.true_state[i] = v.x[i];
  }
  c.u_controller_v = v.u_controller;
  c.u_v = v.u;
  c.supervisor = static_cast<std::uint8_t>(v.supervisor);
  c.trip = static_cast<std::uint8_t>(v.trip);
  c.flags =
      runlog::kCycleTrueState | runlog::kCycleFresh | (v.saturated ? runlog::kCycleSaturated : 0);
  return c;
}

void RunSimulate(const SimulateOptions& o, const CLI::App& app) {
  // the rig file's physics, sensors and drive under the scenario's gain
  Scenario s = ResolveScenario(o.scenario, o.preset, o.gain, o.x0, o.duration_s,
                               app.count("--duration") > 0, o.ideal, o.estimator, o.params);
  if (!o.params.empty()) {
    s.assumptions.push_back("rig: from --params " + o.params);
  }
  s.config.record = !o.out.empty();
  AddScheduledChanges(s.config, o.param_at);
  AddPassedOver(s.config, o.skip_at);
  const bool live = o.live.on(app);
  if (!live && app.count("--speed") > 0)
    throw InputError("--speed: paces a --live run; add --live");
  if (!(o.speed > 0.0) || o.speed > 1000.0) {
    throw InputError(fmt::format("--speed {}: expected more than 0 and at most 1000", o.speed));
  }
  std::unique_ptr<live::Server> server;
  if (live) {
    ValidateSimulation(s.config);
    server = StartLive(o.live, "simulate " + s.name, s.config.rig, EffectiveRailLimit(s.config),
                       s.config.controller.period_s, false, nullptr,
                       s.config.controller.tracking != nullptr);
  }
  // with --live each period paced at `speed` times real time (handed on at
  // start + t_k / speed) and handed on
  const std::int64_t start = rt::NowNs();
  std::int64_t last_wake = start;
  PeriodObserver pace;
  if (server) {
    pace = [&](const PeriodView& v) {
      runlog::CycleRecord c = LiveRecord(v);
      const std::int64_t worked = rt::NowNs();
      const std::int64_t deadline = start + std::llround(v.t / o.speed * 1e9);
      rt::SleepUntilNs(deadline);
      const std::int64_t wake = rt::NowNs();
      c.latency_us = static_cast<float>(std::max<std::int64_t>(0, wake - deadline) * 1e-3);
      c.compute_us = static_cast<float>((worked - last_wake) * 1e-3);
      last_wake = wake;
      server->Push(c);
    };
  }
  // the summary with the first movement as the paper tests Fig 3 (the state
  // 50 ms in, or the last one of a run that fell before)
  const ScenarioRun run = SimulateScenario(s, pace);
  if (server) server->Close(1.0);
  const SimulationResult& r = run.result;
  const nlohmann::json& summary = run.summary;
  const bool have_first = !summary["first_movement"].is_null();
  bool figure = false;
  if (!o.out.empty()) {
    WriteRunFiles(o.out, r, summary);
    // the figure of x, th1, th2 and u, without a browser; a missing gnuplot
    // costs the figure, not the run
    PlotRequest plot;
    plot.csv = (std::filesystem::path(o.out) / "trajectory.csv").string();
    plot.out = (std::filesystem::path(o.out) / "trajectory.svg").string();
    plot.title = fmt::format("cpdip simulate: {}", s.name);
    try {
      PlotCsv(plot);
      figure = true;
    } catch (const ToolError& e) {
      std::cerr << "cpdip: warning: no trajectory.svg: " << e.what() << '\n';
    }
  }
  if (o.json) {
    nlohmann::json j = summary;
    if (server) j["live"] = LiveJson(*server);
    EmitJson(j);
  } else {
    std::cout << SummaryText(summary);
    if (have_first) {
      const auto& f = summary["first_movement"];
      std::cout << fmt::format(
          "first movement (after {:.3f} s): x {}, th1 {}, th2 {} (the paper's Fig 3: +, +, -); "
          "the links {}\n",
          f["at_s"].get<double>(), f["x"].get<std::string>(), f["th1"].get<std::string>(),
          f["th2"].get<std::string>(), r.fell ? "fell" : "were caught");
    }
    if (!o.out.empty()) {
      std::cout << fmt::format(
          "wrote {0}/trajectory.csv, {0}/trajectory.mat, {1}{0}/summary.json\n", o.out,
          figure ? fmt::format("{}/trajectory.svg and ", o.out) : "");
    }
  }
}

struct BatchOptions {
  std::string params;
  std::string scenario, preset, th1 = "-0.1:0.1:5", th2 = "-0.1:0.1:5", gains, out;
  double duration_s = 0.0;
  int threads = 0;
  std::string estimator;
  bool ideal = false, json = false;
};

// "a:b:n" -> n values from a to b
std::vector<double> Range(const std::string& option, const std::string& text) {
  std::string t = text;
  for (char& ch : t) ch = ch == ':' ? ',' : ch;
  const std::vector<double> v = ParseNumberList(option, t, 3);
  if (v[2] < 1 || v[2] > 10000 || v[2] != std::floor(v[2])) {
    throw InputError(
        fmt::format("{} {}: expected FROM:TO:N with a whole N from 1 to 10000", option, text));
  }
  const int n = static_cast<int>(v[2]);
  std::vector<double> out;
  for (int i = 0; i < n; ++i) out.push_back(n == 1 ? v[0] : v[0] + (v[1] - v[0]) * i / (n - 1));
  return out;
}

void RunBatch(const BatchOptions& o, const CLI::App& app) {
  BatchRequest rq;
  // the rig file's physics, sensors and drive under the scenario's gain
  rq.scenario = ResolveScenario(o.scenario, o.preset, "", "", o.duration_s,
                                app.count("--duration") > 0, o.ideal, o.estimator, o.params);
  if (!o.params.empty()) {
    rq.scenario.assumptions.push_back("rig: from --params " + o.params);
  }
  if (!o.gains.empty()) {
    std::size_t start = 0;
    while (start <= o.gains.size()) {
      const std::size_t end = std::min(o.gains.find(';', start), o.gains.size());
      const std::vector<double> k =
          ParseNumberList("--gains", o.gains.substr(start, end - start), 6);
      rq.gains.push_back(Eigen::Map<const Gain>(k.data()));
      start = end + 1;
    }
  }
  if (o.threads < 0 || o.threads > 1024) {
    throw InputError(fmt::format("--threads {}: expected 0 (all cores) to 1024", o.threads));
  }
  rq.threads = o.threads;
  rq.th1 = Range("--th1", o.th1);
  rq.th2 = Range("--th2", o.th2);
  // a progress bar on a terminal; Ctrl-C keeps the runs done so far
  InstallStopHandler();
  Progress progress("batch", o.json);
  progress.Expect(BatchConfigs(rq).size());
  BatchControl control;
  control.stop = &StopFlag();
  control.progress = [&progress](std::size_t n) { progress.Done(n); };
  const BatchAnswer answer = RunBatch(rq, control);
  progress.Finish();
  const nlohmann::json& runs = answer.runs;
  const int fell = answer.fell_count;
  const std::size_t skipped = answer.skipped;
  if (!o.out.empty()) {
    std::ofstream csv(o.out);
    csv << "gain_index,th1_0,th2_0,fell,fell_at_s,x_min_mm,x_max_mm,th1_min_deg,th1_max_deg,"
           "th2_min_deg,th2_max_deg,u_min_v,u_max_v\n";
    for (const auto& j : runs) {
      const auto& rg = j["ranges"];
      csv << fmt::format(
          "{},{},{},{},{},{},{},{},{},{},{},{},{}\n", j["gain_index"].get<int>(),
          j["th1_0"].get<double>(), j["th2_0"].get<double>(), j["fell"].get<bool>() ? 1 : 0,
          j["fell_at_s"].is_null() ? "" : fmt::format("{}", j["fell_at_s"].get<double>()),
          rg["x_mm"][0].get<double>(), rg["x_mm"][1].get<double>(), rg["th1_deg"][0].get<double>(),
          rg["th1_deg"][1].get<double>(), rg["th2_deg"][0].get<double>(),
          rg["th2_deg"][1].get<double>(), rg["u_v"][0].get<double>(), rg["u_v"][1].get<double>());
    }
    if (!csv) throw InputError(fmt::format("--out {}: cannot write", o.out));
  }
  if (o.json) {
    EmitJson({{"runs", runs},
              {"count", runs.size()},
              {"fell", fell},
              {"partial", skipped > 0},
              {"skipped", skipped}});
  } else {
    std::cout << fmt::format("{} runs ({} gains x {} x {} initial angles), {} fell\n", runs.size(),
                             answer.gains, rq.th1.size(), rq.th2.size(), fell);
    for (const auto& j : runs) {
      std::cout << fmt::format(
          "  K#{} th1(0) = {:+.4f} th2(0) = {:+.4f} rad: {}\n", j["gain_index"].get<int>(),
          j["th1_0"].get<double>(), j["th2_0"].get<double>(),
          j["fell"].get<bool>() ? fmt::format("fell at {:.3f} s", j["fell_at_s"].get<double>())
                                : "balanced");
    }
  }
  if (skipped > 0) {
    std::cout.flush();
    std::cerr << fmt::format("cpdip: stopped: {} of {} runs were not run; the output is partial\n",
                             skipped, answer.total);
    throw ExitStatus{kStoppedExit};
  }
}

struct ScenarioOptions {
  std::string preset, check;
  bool plain = false;
};

// cpdip scenario: a complete commented scenario file, or the problems of one
void RunScenario(const ScenarioOptions& o) {
  if (!o.check.empty()) {
    if (!o.preset.empty()) throw InputError("give --check FILE or --preset NAME, not both");
    try {
      const Scenario s = LoadScenarioFile(o.check);
      std::cout << fmt::format("{}: a valid scenario ({} s, {})\n", o.check, s.config.duration_s,
                               s.design ? "an LQR-designed gain" : "a given gain");
    } catch (const InputError& e) {
      const std::string what = e.what();
      const auto lines = static_cast<long>(std::count(what.begin(), what.end(), '\n')) + 1;
      throw InputError(
          fmt::format("{} problem{} in {}:\n{}", lines, lines == 1 ? "" : "s", o.check, what));
    }
    return;
  }
  std::cout << FormatScenario(PresetScenario(o.preset.empty() ? "fig6" : o.preset), !o.plain);
}

}  // namespace

void AddSimulateCommands(CLI::App& app) {
  static ScenarioOptions sc;
  CLI::App* d = app.add_subcommand(
      "scenario", "Print a complete, commented scenario file, or check one (--check FILE)");
  d->add_option(
      "--preset", sc.preset,
      "the preset whose values to print: fig3, fig6 (default), fig7, fig7-literal, fig8, swingup");
  d->add_option("--check", sc.check, "validate FILE and list every problem (exit 2 if any)");
  d->add_flag("--plain", sc.plain, "the keys without their comments");
  d->callback([] { RunScenario(sc); });

  static SimulateOptions opt;
  CLI::App* s = app.add_subcommand(
      "simulate", "Simulate an experiment on the rig (1 ms sampling, encoders, filters, +-10 V)");
  s->add_option("scenario", opt.scenario, "scenario file (TOML); see docs/simulation.md");
  s->add_option("--preset", opt.preset, "fig3, fig6 (default), fig7, fig7-literal, fig8, swingup");
  s->add_option("--params", opt.params, "rig file (TOML) under the scenario's gain (rigs/*.toml)");
  s->add_option("--gain", opt.gain, "K on [x, th1, th2, xd, th1d, th2d] (u = -K (x - x_ref))");
  s->add_option("--x0", opt.x0, "initial state x,th1,th2,xd,th1d,th2d; write --x0=-0.1,...");
  s->add_option("--duration", opt.duration_s, "length of the run, s");
  s->add_flag("--ideal", opt.ideal,
              "exact full-state feedback: no sensors, filters, saturation, disturbance");
  AddEstimatorOption(s, opt.estimator);
  s->add_option("--out", opt.out, "write DIR/trajectory.csv and DIR/summary.json");
  s->add_flag("--json", opt.json, "the summary as JSON on stdout");
  AddLiveOptions(s, opt.live);
  s->add_option("--speed", opt.speed, "with --live: X times real time (default 1)");
  s->add_option("--param-at", opt.param_at,
                "PERIOD:NAME=VALUE: a running loop's change proposed in that period, checked as "
                "one is (docs/tuning.md; refused: exit 2), taken before its Step; repeatable");
  s->add_option("--skip-at", opt.skip_at,
                "PERIOD:N: N periods passed over after PERIOD, as a logged run's overrun (its "
                "cycles jump from PERIOD to PERIOD+N+1): the command held, the rig moving; "
                "repeatable");
  s->callback([s] { RunSimulate(opt, *s); });

  static BatchOptions b;
  CLI::App* c = app.add_subcommand(
      "batch", "Run a grid of initial angles (and a list of gains) on all cores");
  c->add_option("scenario", b.scenario, "scenario file (TOML)");
  c->add_option("--preset", b.preset, "the base scenario (default fig6)");
  c->add_option("--params", b.params, "rig file (TOML) under the scenario's gain");
  c->add_option("--th1", b.th1, "initial th1 grid FROM:TO:N, rad (default -0.1:0.1:5)");
  c->add_option("--th2", b.th2, "initial th2 grid FROM:TO:N, rad (default -0.1:0.1:5)");
  c->add_option("--gains", b.gains,
                "gains to compare, 'k1,..,k6;k1,..,k6' (default the scenario's)");
  c->add_option("--duration", b.duration_s, "length of each run, s");
  c->add_option("--threads", b.threads, "threads (default 0: all cores)");
  c->add_flag("--ideal", b.ideal, "exact full-state feedback");
  AddEstimatorOption(c, b.estimator);
  c->add_option("--out", b.out, "write one CSV row per run here");
  c->add_flag("--json", b.json, "all runs as JSON on stdout");
  c->callback([c] { RunBatch(b, *c); });
}

}  // namespace cpdip::cli
