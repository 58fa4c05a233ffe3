#include "cpdip/docs/simulation.hpp"

#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "cpdip/core/error.hpp"
#include "cpdip/core/units.hpp"
#include "cpdip/docs/format.hpp"
#include "cpdip/io/mat_file.hpp"
#include "cpdip/io/trajectory_file.hpp"

namespace cpdip::docs {
// a swing-up's run against its plan: the largest |x - x_plan| of the true
// state per coordinate over the plan, and where the run ended
nlohmann::json SwingupJson(const Scenario& s, const SimulationResult& r) {
  const TrackingSchedule* plan = s.config.controller.tracking.get();
  if (plan == nullptr) return nullptr;
  const State worst = r.tracking_error_max.value_or(State::Zero());
  const State& xf = r.final_state;
  nlohmann::json replanning = nullptr;
  if (s.config.replanning) {
    // the periods a replanned schedule took effect in, as seconds
    std::vector<double> at;
    for (const std::int64_t k : r.schedule_switches) {
      at.push_back(static_cast<double>(k) * s.config.controller.period_s);
    }
    replanning = {{"interval_s", s.config.replanning->interval_s},
                  {"latency_s", s.config.replanning->latency_s},
                  {"asked", r.replans},
                  {"switched_at_s", at}};
  }
  const State& box = s.config.controller.catch_region;
  const nlohmann::json early =
      (box.array() > 0.0).any() ? nlohmann::json{{"half_widths", StateJson(box)}} : nullptr;
  return {{"plan_duration_s", plan->samples() * plan->period_s},
          {"caught_at_s", r.caught_at_s ? nlohmann::json(*r.caught_at_s) : nullptr},
          {"early_catch", early},
          {"replanning", replanning},
          {"tracking_error_max", StateJson(worst)},
          {"final",
           {{"x_m", xf[0]},
            {"th1_deg", xf[1] * kDegPerRad},
            {"th12_deg", (xf[1] + xf[2]) * kDegPerRad}}},
          {"balanced", !r.fell && !r.tripped && SwingupBalancedAt(xf)}};
}

bool SwingupBalancedAt(const State& x) {
  // `roa`'s criterion at the end: both links within 1 deg, the cart within 5 cm
  return std::abs(x[1]) * kDegPerRad < 1.0 && std::abs(x[1] + x[2]) * kDegPerRad < 1.0 &&
         std::abs(x[0]) < 0.05;
}

nlohmann::json SummaryJson(const Scenario& s, const SimulationResult& r) {
  const SimulationSummary& m = r.summary;
  nlohmann::json j;
  j["scenario"] = s.name;
  j["fell"] = r.fell;
  j["fell_at_s"] = r.fell_at_s ? nlohmann::json(*r.fell_at_s) : nlohmann::json(nullptr);
  j["fell_reason"] = r.fell_reason;
  j["tripped"] = r.tripped;
  j["trip_at_s"] = r.trip_at_s ? nlohmann::json(*r.trip_at_s) : nlohmann::json(nullptr);
  j["trip_reason"] = r.tripped ? nlohmann::json(r.trip_reason) : nlohmann::json(nullptr);
  j["trip_detail"] = r.tripped ? nlohmann::json(r.trip_detail) : nlohmann::json(nullptr);
  j["ranges"] = {{"x_mm", {m.x_min * 1e3, m.x_max * 1e3}},
                 {"th1_deg", {m.th1_min * kDegPerRad, m.th1_max * kDegPerRad}},
                 {"th2_deg", {m.th2_min * kDegPerRad, m.th2_max * kDegPerRad}},
                 {"u_v", {m.u_min, m.u_max}}};
  j["rms"] = {{"x_mm", m.x_rms * 1e3},
              {"th1_deg", m.th1_rms * kDegPerRad},
              {"th2_deg", m.th2_rms * kDegPerRad},
              {"u_v", m.u_rms}};
  j["settling_time_s"] =
      m.settling_time_s ? nlohmann::json(*m.settling_time_s) : nlohmann::json(nullptr);
  j["saturated_fraction"] = m.saturated_fraction;
  j["duration_s"] = s.config.duration_s;
  j["samples"] = m.samples;
  j["skipped"] = r.skipped_periods;  // passed over as --skip-at asked, as a run's JSON counts them
  j["ideal"] = s.config.ideal;
  j["seed"] = s.config.seed;
  j["gain"] = VectorJson(s.config.controller.K.transpose());
  j["assumptions"] = s.assumptions;
  j["swingup"] = SwingupJson(s, r);
  return j;
}

nlohmann::json MovementJson(const State& x, const State& x0, double t) {
  const State d = x - x0;
  const auto sign = [](double v) { return v > 0 ? "+" : (v < 0 ? "-" : "0"); };
  return {{"x", sign(d[0])},
          {"th1", sign(d[1])},
          {"th2", sign(d[2])},
          {"at_s", t},
          {"as_paper", d[0] > 0 && d[1] > 0 && d[2] < 0}};
}

nlohmann::json FirstMovement(const std::vector<Sample>& trajectory, const State& x0) {
  if (trajectory.empty()) return nullptr;
  std::size_t k = 0;
  while (k + 1 < trajectory.size() && trajectory[k + 1].t <= 0.05 + 1e-12) ++k;
  return MovementJson(trajectory[k].x, x0, trajectory[k].t);
}

ScenarioRun SimulateScenario(const Scenario& s, const PeriodObserver& observer) {
  const long k_first = std::lround(0.05 / s.config.controller.period_s);
  State first_x = State::Zero();
  double first_t = 0.0;
  bool have_first = false;
  ScenarioRun run;
  run.result = Simulate(s.config, [&](const PeriodView& v) {
    if (v.k <= k_first) {
      first_x = v.x;
      first_t = v.t;
      have_first = true;
    }
    if (observer) observer(v);
  });
  run.summary = SummaryJson(s, run.result);
  // (Fig 3's test of the first movement from near upright: none for a
  // swing-up, which starts hanging along its plan)
  const bool swingup = s.config.controller.tracking != nullptr;
  run.summary["first_movement"] = have_first && !swingup
                                      ? MovementJson(first_x, s.config.x0, first_t)
                                      : nlohmann::json(nullptr);
  run.summary["caught"] = !run.result.fell;
  return run;
}

std::string SummaryText(const nlohmann::json& j) {
  const auto range = [&](const char* key, const char* unit) {
    return fmt::format("{:>9.3f} .. {:<9.3f} {}", j["ranges"][key][0].get<double>(),
                       j["ranges"][key][1].get<double>(), unit);
  };
  std::string out = fmt::format(
      "scenario {}: {}\n", j["scenario"].get<std::string>(),
      j["fell"].get<bool>() ? fmt::format("FELL at {:.3f} s ({})", j["fell_at_s"].get<double>(),
                                          j["fell_reason"].get<std::string>())
                            : "balanced to the end");
  if (j["tripped"].get<bool>()) {
    out += fmt::format("  supervisor TRIPPED: {}\n", j["trip_detail"].get<std::string>());
  }
  out += "  cart x  " + range("x_mm", "mm") + "\n";
  out += "  th1     " + range("th1_deg", "deg") + "\n";
  out += "  th2     " + range("th2_deg", "deg") + "\n";
  out += "  u       " + range("u_v", "V") + "\n";
  out += fmt::format("  rms: x {:.3f} mm, th1 {:.3f} deg, th2 {:.3f} deg, u {:.3f} V\n",
                     j["rms"]["x_mm"].get<double>(), j["rms"]["th1_deg"].get<double>(),
                     j["rms"]["th2_deg"].get<double>(), j["rms"]["u_v"].get<double>());
  out += fmt::format("  settled (10 mm, 1 deg) from: {}; saturated {:.1f}% of the periods\n",
                     j["settling_time_s"].is_null()
                         ? std::string("never")
                         : fmt::format("{:.3f} s", j["settling_time_s"].get<double>()),
                     100.0 * j["saturated_fraction"].get<double>());
  if (!j["swingup"].is_null()) {
    const auto& w = j["swingup"];
    const auto& e = w["tracking_error_max"];
    out += fmt::format(
        "  swing-up: plan {:.3f} s; largest |x - x_plan| {:.4f} m, th1 {:.4f} rad, th2 {:.4f} "
        "rad; at the end x {:.4f} m, th1 {:.3f} deg, th1 + th2 {:.3f} deg: {}\n",
        w["plan_duration_s"].get<double>(), e["x_m"].get<double>(), e["th1_rad"].get<double>(),
        e["th2_rad"].get<double>(), w["final"]["x_m"].get<double>(),
        w["final"]["th1_deg"].get<double>(), w["final"]["th12_deg"].get<double>(),
        w["balanced"].get<bool>() ? "balanced" : "NOT balanced");
    if (const auto& p = w["replanning"]; !p.is_null()) {
      out += fmt::format(
          "  replanned every {} s from the estimate, each in effect {} s later: {} of {} plans "
          "switched to\n",
          p["interval_s"].get<double>(), p["latency_s"].get<double>(), p["switched_at_s"].size(),
          p["asked"].get<int>());
    }
    if (const auto& c = w["early_catch"]; !c.is_null()) {
      const auto& h = c["half_widths"];
      out += fmt::format(
          "  early catch inside |x| <= {:.4f} m, |th1| <= {:.4f} rad, |th2| <= {:.4f} rad, |xd| <= "
          "{:.4f} m/s, |th1d| <= {:.4f} rad/s, |th2d| <= {:.4f} rad/s: {}\n",
          h["x_m"].get<double>(), h["th1_rad"].get<double>(), h["th2_rad"].get<double>(),
          h["xd_m_s"].get<double>(), h["th1d_rad_s"].get<double>(), h["th2d_rad_s"].get<double>(),
          w["caught_at_s"].is_null()
              ? std::string("not caught")
              : fmt::format("caught at {:.3f} s", w["caught_at_s"].get<double>()));
    }
  }
  out += "  assumptions:\n";
  for (const auto& a : j["assumptions"]) out += "    - " + a.get<std::string>() + "\n";
  return out;
}

std::vector<SimulationConfig> BatchConfigs(const BatchRequest& rq) {
  if (rq.th1.empty() || rq.th2.empty()) {
    throw InputError("batch: expected at least one initial angle of each link (th1, th2)");
  }
  for (const std::vector<double>* v : {&rq.th1, &rq.th2}) {
    for (double a : *v) {
      if (!std::isfinite(a)) throw InputError("batch: expected finite initial angles, rad");
    }
  }
  if (rq.threads < 0 || rq.threads > 1024) {
    throw InputError(fmt::format("threads {}: expected 0 (all cores) to 1024", rq.threads));
  }
  const std::vector<Gain> gains =
      rq.gains.empty() ? std::vector<Gain>{rq.scenario.config.controller.K} : rq.gains;
  std::vector<SimulationConfig> configs;
  configs.reserve(gains.size() * rq.th1.size() * rq.th2.size());
  for (const Gain& k : gains) {
    for (double a : rq.th1) {
      for (double b : rq.th2) {
        SimulationConfig c = rq.scenario.config;
        c.controller.K = k;
        c.x0[1] = a;
        c.x0[2] = b;
        c.record = false;
        configs.push_back(std::move(c));
      }
    }
  }
  return configs;
}

BatchAnswer RunBatch(const BatchRequest& rq, const BatchControl& control) {
  const std::vector<SimulationConfig> configs = BatchConfigs(rq);
  const std::vector<SimulationResult> results = SimulateBatch(configs, rq.threads, control);
  BatchAnswer a;
  a.total = results.size();
  a.gains = rq.gains.empty() ? 1 : rq.gains.size();
  // each run's assumptions say what it ran: its gain and its switch-on
  Scenario run = rq.scenario;
  const auto replace = [&run](std::string_view topic, std::string text) {
    std::erase_if(run.assumptions, [&](const std::string& x) { return x.starts_with(topic); });
    run.assumptions.push_back(std::move(text));
  };
  const std::size_t per_gain = rq.th1.size() * rq.th2.size();
  for (std::size_t i = 0; i < results.size(); ++i) {
    if (results[i].skipped) {
      ++a.skipped;
      continue;
    }
    const int g = static_cast<int>(i / per_gain);
    const double th1 = configs[i].x0[1], th2 = configs[i].x0[2];
    run.config.controller.K = configs[i].controller.K;
    run.config.x0 = configs[i].x0;
    replace("switch-on", fmt::format("switch-on at th1 = {}, th2 = {} rad (the batch's grid)",
                                     FormatNumber(th1), FormatNumber(th2)));
    if (!rq.gains.empty()) {
      replace("gain", fmt::format("gain: K#{} of {}", g, rq.gains_name));
    }
    nlohmann::json j = SummaryJson(run, results[i]);
    j["gain_index"] = g;
    j["th1_0"] = th1;
    j["th2_0"] = th2;
    a.runs.push_back(std::move(j));
    a.gain_index.push_back(g);
    a.th1_0.push_back(th1);
    a.th2_0.push_back(th2);
    a.fell.push_back(results[i].fell);
    a.fell_count += results[i].fell ? 1 : 0;
  }
  return a;
}

void WriteRunFiles(const std::string& dir, const SimulationResult& r,
                   const nlohmann::json& summary) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec)
    throw InputError(fmt::format("--out {}: cannot create the folder: {}", dir, ec.message()));
  WriteTrajectoryCsv(std::filesystem::path(dir) / "trajectory.csv", r.trajectory);
  mat::WriteTrajectoryMat(std::filesystem::path(dir) / "trajectory.mat", r.trajectory);
  std::ofstream js(std::filesystem::path(dir) / "summary.json");
  js << summary.dump(2) << '\n';
  if (!js) throw InputError(fmt::format("--out {}: cannot write the run's files", dir));
}

}  // namespace cpdip::docs
