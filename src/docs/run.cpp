#include "cpdip/docs/run.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <ctime>
#include <memory>
#include <optional>
#include <tuple>

#include "cpdip/core/error.hpp"
#include "cpdip/core/units.hpp"
#include "cpdip/docs/format.hpp"
#include "cpdip/docs/simulation.hpp"
#include "cpdip/io/rig_file.hpp"
#include "cpdip/runtime/log.hpp"
#include "cpdip/runtime/loop_plant.hpp"
#include "cpdip/runtime/serial.hpp"
#include "cpdip/runtime/udp.hpp"

namespace cpdip::docs {

nlohmann::json RangeJson(const rt::Range& r, double scale) {
  if (!r.any) return nullptr;
  return {r.min * scale, r.max * scale};
}

nlohmann::json RealtimeJson(const rt::RealtimeStatus& s) {
  return {{"sched_fifo", s.sched_fifo},
          {"priority", s.priority},
          {"memory_locked", s.memory_locked},
          {"cpu", s.cpu < 0 ? nlohmann::json(nullptr) : nlohmann::json(s.cpu)},
          {"notes", s.notes}};
}

double Us(std::int64_t ns) { return static_cast<double>(ns) * 1e-3; }

nlohmann::json LatencyJson(const rt::Histogram& h, bool p999) {
  nlohmann::json j = {
      {"p50", Us(h.QuantileNs(0.5))}, {"p99", Us(h.QuantileNs(0.99))}, {"max", Us(h.max_ns())}};
  if (p999) j["p999"] = Us(h.QuantileNs(0.999));
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& [edge, count] : h.Summary()) rows.push_back({Us(edge), count});
  j["histogram"] = rows;  // [upper edge us, count]
  return j;
}

std::string UtcNow() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char text[32];
  std::strftime(text, sizeof(text), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text;
}

rt::RealtimeRequest RealtimeRequestFor(bool no_rt, int priority, int cpu,
                                       const std::string& priority_name,
                                       const std::string& cpu_name) {
  rt::RealtimeRequest r;
  if (no_rt) {
    r.lock_memory = false;
    r.fifo_priority = 0;
    r.cpu = -2;
    return r;
  }
  if (priority < 0 || priority > 99) {
    throw InputError(fmt::format("{} {}: expected 0 (SCHED_OTHER) to 99", priority_name, priority));
  }
  const std::vector<int> cpus = rt::AllowedCpus();
  if (cpu >= 0 && std::find(cpus.begin(), cpus.end(), cpu) == cpus.end()) {
    std::string list;
    for (int c : cpus) list += (list.empty() ? "" : ", ") + std::to_string(c);
    throw InputError(
        fmt::format("{} {}: not a core this process may use ({})", cpu_name, cpu, list));
  }
  if (cpu < -1) throw InputError(fmt::format("{} {}: expected a core number", cpu_name, cpu));
  r.fifo_priority = priority;
  r.cpu = cpu;
  return r;
}

rt::RunnerConfig RunnerConfigFor(const SimulationConfig& config) {
  SimulationConfig c = config;
  if (!c.supervisor.cart_travel_m) c.supervisor.cart_travel_m = EffectiveRailLimit(c);
  if (!c.supervisor.angle_window_rad) c.supervisor.angle_window_rad = c.angle_limit_rad;
  rt::RunnerConfig cfg;
  cfg.controller = EffectiveControllerParams(c);
  cfg.limits = EffectiveSupervisorLimits(c);
  cfg.duration_s = c.duration_s;
  rt::SetPrediction(cfg, c.rig);
  if (c.replanning) {
    std::tie(cfg.replan_every, cfg.replan_latency) = c.replanning->InPeriods(c.controller.period_s);
    if (c.replanning->make) cfg.replanner = c.replanning->make(c);
  }
  return cfg;
}

std::shared_ptr<rt::Tuner> MakeTuner(const Scenario& s, const std::string& token) {
  const rt::RunnerConfig cfg = RunnerConfigFor(s.config);
  return std::make_shared<rt::Tuner>(TuningModelFor(s.config, cfg.controller, cfg.limits), token);
}

nlohmann::json ParametersJson(const std::vector<rt::ParameterValue>& values) {
  nlohmann::json j = nlohmann::json::object();
  for (const rt::ParameterValue& v : values) {
    bool known = true;
    for (double x : v.numbers) known = known && std::isfinite(x);
    if (!known) {
      j[v.name] = nullptr;
    } else if (v.boolean) {
      j[v.name] = v.numbers[0] != 0.0;
    } else if (v.numbers.size() == 1) {
      j[v.name] = v.numbers[0];
    } else {
      j[v.name] = v.numbers;
    }
  }
  return j;
}

namespace {

// a replanned swing-up's plans (simulate's "replanning", with what became
// of each in real time); null without replanning
nlohmann::json ReplansJson(const rt::RunnerConfig& cfg, const rt::RunnerResult::Replans& r) {
  if (!cfg.replanner) return nullptr;
  const double ts = cfg.controller.period_s;
  std::vector<double> at;
  for (const std::int64_t k : r.switched_at) at.push_back(static_cast<double>(k) * ts);
  return {{"interval_s", static_cast<double>(cfg.replan_every) * ts},
          {"latency_s", static_cast<double>(cfg.replan_latency) * ts},
          {"asked", r.asked},
          {"switched_at_s", at},
          {"late", r.late},
          {"refused", r.refused},
          {"no_plan", r.no_plan},
          {"busy", r.busy}};
}

// what a tuned run changed (null when it could not be tuned)
nlohmann::json TuningJson(const rt::RunnerConfig& cfg, const rt::RunnerResult& r) {
  if (!cfg.tuner) return nullptr;
  const rt::Tuner::Counts n = cfg.tuner->counts();
  const rt::RunnerResult::Tuning& t = r.tuning;
  return {{"parameters", ParametersJson(cfg.tuner->Get())},
          {"accepted", n.accepted},
          {"refused", n.refused},
          {"applied", t.applied},
          {"reverted", t.reverted},
          {"in_force_request", t.in_force},
          {"last_reverted_request",
           t.last_reverted == 0 ? nlohmann::json(nullptr) : nlohmann::json(t.last_reverted)},
          {"last_applied_at_s",
           t.last_applied_at < 0
               ? nlohmann::json(nullptr)
               : nlohmann::json(static_cast<double>(t.last_applied_at) * cfg.controller.period_s)},
          {"trips", t.trips},
          {"rearms", t.rearms},
          {"last_trip", t.last_trip.reason == TripReason::kNone
                            ? nlohmann::json(nullptr)
                            : nlohmann::json(Describe(t.last_trip))},
          {"floors",
           {{"min_gain_margin", cfg.tuner->model().settings().min_gain_margin},
            {"min_phase_margin_deg", cfg.tuner->model().settings().min_phase_margin_deg},
            {"revert_within_s", cfg.tuner->model().settings().revert_within_s}}}};
}

nlohmann::json RunJson(const rt::RunnerConfig& cfg, const rt::RunnerResult& r,
                       const rt::RealtimeStatus& rts, const runlog::Writer* log,
                       const std::string& plant, const std::string& arm) {
  nlohmann::json j;
  j["tuning"] = TuningJson(cfg, r);
  j["cycles"] = r.cycles;
  j["executed"] = r.executed;
  j["overruns"] = r.overruns;
  j["skipped"] = r.skipped;
  j["predicted"] = r.predicted;
  j["plant"] = plant;
  j["arm"] = arm;
  j["armed_at_s"] = r.armed_at_s ? nlohmann::json(*r.armed_at_s) : nlohmann::json(nullptr);
  const bool tripped = r.trip.reason != TripReason::kNone;
  j["tripped"] = tripped;
  j["trip_reason"] = tripped ? nlohmann::json(ToString(r.trip.reason)) : nlohmann::json(nullptr);
  j["trip_at_s"] = tripped ? nlohmann::json(r.trip.t_s) : nlohmann::json(nullptr);
  j["trip_detail"] = tripped ? nlohmann::json(Describe(r.trip)) : nlohmann::json(nullptr);
  j["stopped_by"] = rt::ToString(r.stopped_by);
  j["latency_us"] = LatencyJson(r.latency, true);
  j["compute_us"] = LatencyJson(r.compute, false);
  const rt::PacketCounts& p = r.packets;
  j["packets"] = {{"sent", p.sent},
                  {"received", p.received},
                  {"lost", p.lost},
                  {"late", p.late},
                  {"rejected", p.rejected},
                  {"lost_measurements", p.lost_measurements},
                  {"send_failed", p.send_failed},
                  {"framing_errors", p.framing_errors},
                  {"link_failures", p.link_failures}};
  // a network plant that never sent one valid measurement: nothing ran
  j["plant_answered"] = plant == "sim" || p.received > 0;
  j["ranges"] = {{"x_mm", RangeJson(r.x_m, 1e3)},
                 {"th1_deg", RangeJson(r.th1_rad, kDegPerRad)},
                 {"th2_deg", RangeJson(r.th2_rad, kDegPerRad)},
                 {"u_v", RangeJson(r.u_v, 1.0)}};
  if (r.tracking_error_max) {
    // judged on the estimate at the end (a rig gives no true state), as a
    // simulated swing-up is on its true state
    const State& xe = r.last_estimate;
    j["swingup"] = {
        {"caught_at_s", r.caught_at_s ? nlohmann::json(*r.caught_at_s) : nullptr},
        {"replanning", ReplansJson(cfg, r.replans)},
        {"tracking_error_max", StateJson(*r.tracking_error_max)},
        {"final_estimate",
         {{"x_m", xe[0]},
          {"th1_deg", xe[1] * kDegPerRad},
          {"th12_deg", (xe[1] + xe[2]) * kDegPerRad}}},
        {"balanced",
         tripped ? false : r.caught_at_s.has_value() && AllFinite(xe) && SwingupBalancedAt(xe)}};
  } else {
    j["swingup"] = nullptr;
  }
  j["realtime"] = RealtimeJson(rts);
  if (log != nullptr) {
    const runlog::Writer::Stats s = log->stats();
    j["log"] = {{"path", log->path().string()},
                {"records", s.records},
                {"bytes", s.bytes},
                {"dropped", s.dropped},
                {"syncs", s.syncs},
                {"max_sync_gap_ms", s.max_sync_gap_s * 1e3},
                {"write_errors", s.write_errors}};
  } else {
    j["log"] = nullptr;
  }
  return j;
}

}  // namespace

// The run as `cpdip run` does it (docs/realtime.md), shared with the Python
// module.
RunOutcome RunRealtime(const RunRequest& rq, const std::atomic<bool>* stop, rt::CycleTap* tap,
                       const std::function<void(const std::string&)>& ready,
                       const std::function<void(const std::vector<int>&)>& pin) {
  const Scenario& s = rq.scenario;
  ValidateSimulation(s.config);
  const bool sim = rq.plant == "sim";
  std::optional<rt::Endpoint> peer;
  std::optional<rt::SerialLine> line;
  if (!sim) {
    if (rq.plant.starts_with("udp://")) {
      peer = rt::ParseEndpoint(std::string_view(rq.plant).substr(6), rq.plant_name);
    } else if (rq.plant.starts_with("serial:")) {
      line = rt::ParseSerialTarget(rq.plant, rq.plant_name);
      rt::CheckSerialLine(*line, s.config.controller.period_s, rq.plant_name);
    } else {
      throw InputError(
          fmt::format("{} {}: expected sim or udp://HOST:PORT (or serial:PATH[?baud=N])",
                      rq.plant_name, rq.plant));
    }
    if (s.config.ideal) {
      throw InputError(fmt::format(
          "{} {}: the scenario is ideal (full-state feedback); a rig on a link sends encoder "
          "counts",
          rq.plant_name, rq.plant));
    }
  }
  rt::RunnerConfig cfg = RunnerConfigFor(s.config);
  const std::string arm = rq.arm.empty() ? (sim ? "immediate" : "auto") : rq.arm;
  if (arm != "immediate" && arm != "auto") {
    throw InputError(fmt::format("{} {}: expected immediate or auto", rq.arm_name, arm));
  }
  cfg.arm = arm == "auto" ? rt::ArmMode::kAuto : rt::ArmMode::kImmediate;
  cfg.arm_window_rad = rq.arm_window_deg / kDegPerRad;
  cfg.max_overruns = rq.max_overruns;
  cfg.silence_limit = rq.silence_limit;
  cfg.tuner = rq.tuner;
  cfg.rearm = rq.rearm;
  cfg.Validate();

  std::unique_ptr<rt::LoopPlant> plant;
  if (sim) {
    plant = std::make_unique<rt::SimulatedLoopPlant>(EffectivePlantParams(s.config), s.config.x0);
  } else if (line) {
    plant = std::make_unique<rt::SerialPlant>(*line);
    if (ready) ready(fmt::format("on {} at {} baud", line->path, line->baud));
  } else {
    auto p = std::make_unique<rt::UdpPlant>(*peer);
    if (ready) ready(fmt::format("to {} from local port {}", peer->text, p->local_port()));
    plant = std::move(p);
  }
  // real time first, so that the log's writer thread starts off the loop's core
  const std::vector<int> cpus = rt::AllowedCpus();
  const rt::RealtimeStatus rts = rt::ApplyRealtime(rq.realtime);
  std::vector<int> writer_cpus;
  for (int c : cpus) {
    if (c != rts.cpu) writer_cpus.push_back(c);
  }
  if (pin) pin(writer_cpus);
  cfg.helper_cpus = writer_cpus;  // the planner too, off the loop's core
  std::unique_ptr<runlog::Writer> log;
  if (!rq.log.empty()) {
    nlohmann::json h;
    h["format"] = "cpdip-runtime-log";
    h["format_version"] = 1;
    h["program"] = rq.program;
    h["started_utc"] = UtcNow();
    h["plant"] = rq.plant;
    h["arm"] = arm;
    h["scenario_name"] = s.name;
    h["scenario"] = FormatScenario(s, false);
    h["rig"] = FormatRig(s.config.rig, false);
    h["gain"] = VectorJson(cfg.controller.K.transpose());
    h["x_ref"] = VectorJson(cfg.controller.x_ref);
    h["period_s"] = cfg.controller.period_s;
    h["duration_s"] = cfg.duration_s;
    h["max_overruns"] = cfg.max_overruns;
    h["silence_limit"] = cfg.silence_limit;
    h["limits"] = {{"cart_travel_m", cfg.limits.cart_travel_m},
                   {"angle_window_rad", cfg.limits.angle_window_rad},
                   {"cart_rate_m_per_s", cfg.limits.cart_rate_m_per_s},
                   {"link_rate_rad_per_s", cfg.limits.link_rate_rad_per_s},
                   {"stale_after_s", cfg.limits.stale_after_s}};
    h["realtime"] = RealtimeJson(rts);
    if (rq.tuner) {
      h["tuning"] = {
          {"parameters", ParametersJson(rq.tuner->Get())},
          {"floors",
           {{"min_gain_margin", rq.tuner->model().settings().min_gain_margin},
            {"min_phase_margin_deg", rq.tuner->model().settings().min_phase_margin_deg}}}};
    }
    log = std::make_unique<runlog::Writer>(rq.log, h.dump(), writer_cpus);
  }
  if (rq.tuner) rq.tuner->SetLog(log.get());
  RunOutcome out;
  rt::RunLoop(cfg, *plant, log.get(), stop, out.result, tap);
  if (rq.tuner) rq.tuner->SetLog(nullptr);  // (a set after the loop: no log to write)
  if (log) log->Close();
  out.doc = RunJson(cfg, out.result, rts, log.get(), rq.plant, arm);
  const rt::Histogram* age = plant->measurement_age();
  out.doc["measurement_age_us"] =
      age != nullptr && age->count() > 0 ? LatencyJson(*age, true) : nlohmann::json(nullptr);
  return out;
}

std::string RunText(const nlohmann::json& j) {
  std::string out = fmt::format(
      "cpdip run: {} cycles against {}, stopped by {}{}\n", j["cycles"].get<std::uint64_t>(),
      j["plant"].get<std::string>(), j["stopped_by"].get<std::string>(),
      j["tripped"].get<bool>() ? ": " + j["trip_detail"].get<std::string>() : "");
  const auto& l = j["latency_us"];
  const auto& c = j["compute_us"];
  out += fmt::format(
      "  wake-up latency  p50 {:.1f} us, p99 {:.1f} us, p99.9 {:.1f} us, max {:.1f} us\n",
      l["p50"].get<double>(), l["p99"].get<double>(), l["p999"].get<double>(),
      l["max"].get<double>());
  out += fmt::format("  compute time     p50 {:.1f} us, p99 {:.1f} us, max {:.1f} us\n",
                     c["p50"].get<double>(), c["p99"].get<double>(), c["max"].get<double>());
  std::string rows;
  for (const auto& row : l["histogram"]) {
    rows += fmt::format("{}{}: {}", rows.empty() ? "" : ", ",
                        row[0].get<double>() >= 1e3
                            ? fmt::format("<= {:g} ms", row[0].get<double>() * 1e-3)
                            : fmt::format("<= {:g} us", row[0].get<double>()),
                        row[1].get<std::uint64_t>());
  }
  out += "  latency histogram: " + rows + "\n";
  out += fmt::format("  overruns {} (periods skipped {}), periods on prediction {}\n",
                     j["overruns"].get<std::uint64_t>(), j["skipped"].get<std::uint64_t>(),
                     j["predicted"].get<std::uint64_t>());
  const auto& p = j["packets"];
  if (j["plant"].get<std::string>() != "sim") {
    out += fmt::format("  packets: sent {}, received {}, lost {}, late {}, rejected {}\n",
                       p["sent"].get<std::uint64_t>(), p["received"].get<std::uint64_t>(),
                       p["lost"].get<std::uint64_t>(), p["late"].get<std::uint64_t>(),
                       p["rejected"].get<std::uint64_t>());
    if (const auto& a = j["measurement_age_us"]; a.is_object()) {
      out += fmt::format(
          "  measurement age (since the command it reports applied went out)  p50 {:.1f} us, "
          "p99 {:.1f} us, max {:.1f} us\n",
          a["p50"].get<double>(), a["p99"].get<double>(), a["max"].get<double>());
    }
  }
  const auto range = [&](const char* key, const char* unit) {
    const auto& r = j["ranges"][key];
    return r.is_null()
               ? std::string("-")
               : fmt::format("{:.3f} .. {:.3f} {}", r[0].get<double>(), r[1].get<double>(), unit);
  };
  out += fmt::format("  measured x {}, th1 {}, th2 {}; command {}\n", range("x_mm", "mm"),
                     range("th1_deg", "deg"), range("th2_deg", "deg"), range("u_v", "V"));
  if (!j["swingup"].is_null()) {
    const auto& w = j["swingup"];
    const auto& e = w["tracking_error_max"];
    const auto& f = w["final_estimate"];
    out += fmt::format(
        "  swing-up: {}; largest |estimate - plan| {:.4f} m, th1 {:.4f} rad, th2 {:.4f} rad; at "
        "the end (estimate) x {:.4f} m, th1 {:.3f} deg, th1 + th2 {:.3f} deg: {}\n",
        w["caught_at_s"].is_null()
            ? std::string("not caught")
            : fmt::format("caught at {:.3f} s", w["caught_at_s"].get<double>()),
        e["x_m"].get<double>(), e["th1_rad"].get<double>(), e["th2_rad"].get<double>(),
        f["x_m"].get<double>(), f["th1_deg"].get<double>(), f["th12_deg"].get<double>(),
        w["balanced"].get<bool>() ? "balanced" : "NOT balanced");
    if (const auto& p = w["replanning"]; !p.is_null()) {
      out += fmt::format(
          "  replanned every {} s from the estimate, each due {} s later: {} of {} plans switched "
          "to ({} late, {} refused, {} without a plan; {} not asked, the planner busy)\n",
          p["interval_s"].get<double>(), p["latency_s"].get<double>(), p["switched_at_s"].size(),
          p["asked"].get<std::uint64_t>(), p["late"].get<std::uint64_t>(),
          p["refused"].get<std::uint64_t>(), p["no_plan"].get<std::uint64_t>(),
          p["busy"].get<std::uint64_t>());
    }
  }
  const auto& rt = j["realtime"];
  out += fmt::format("  real time: SCHED_FIFO {}, memory locked {}, cpu {}\n",
                     rt["sched_fifo"].get<bool>() ? "yes" : "no",
                     rt["memory_locked"].get<bool>() ? "yes" : "no",
                     rt["cpu"].is_null() ? std::string("not pinned") : rt["cpu"].dump());
  for (const auto& n : rt["notes"]) out += "  note: " + n.get<std::string>() + "\n";
  if (!j["plant_answered"].get<bool>()) {
    out +=
        "  note: the plant never answered (no valid measurement): is it running, and at that "
        "address?\n";
  }
  if (!j["log"].is_null()) {
    out += fmt::format(
        "  log {}: {} records, {} bytes, {} dropped\n", j["log"]["path"].get<std::string>(),
        j["log"]["records"].get<std::uint64_t>(), j["log"]["bytes"].get<std::uint64_t>(),
        j["log"]["dropped"].get<std::uint64_t>());
  }
  return out;
}

}  // namespace cpdip::docs
