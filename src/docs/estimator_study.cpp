// cpdip study estimator: eq 32's filters beside the Kalman filter and the
// EKF (issue 29) on the paper's experiments, on Fig 7 with more noise, and
// along Fig 3's ray.

#include <fmt/format.h>

#include <cmath>
#include <string>
#include <vector>

#include "cpdip/core/units.hpp"
#include "cpdip/docs/reach.hpp"
#include "cpdip/docs/study.hpp"
#include "cpdip/io/scenario_file.hpp"
#include "cpdip/reach/reach.hpp"

namespace cpdip::docs {
namespace {

constexpr EstimatorKind kKinds[] = {EstimatorKind::kFilters, EstimatorKind::kKalman,
                                    EstimatorKind::kExtendedKalman};

struct Case {
  std::string name, preset;
  double noise_scale;  ///< of the noise's standard deviation
};

nlohmann::json RunJson(const SimulationResult& r) {
  const SimulationSummary& s = r.summary;
  nlohmann::json j;
  j["fell"] = r.fell;
  j["fell_at_s"] = r.fell_at_s ? nlohmann::json(*r.fell_at_s) : nlohmann::json(nullptr);
  j["tripped"] = r.tripped;
  j["ranges"] = {{"x_mm", {1e3 * s.x_min, 1e3 * s.x_max}},
                 {"th1_deg", {s.th1_min / kRadPerDeg, s.th1_max / kRadPerDeg}},
                 {"th2_deg", {s.th2_min / kRadPerDeg, s.th2_max / kRadPerDeg}},
                 {"u_v", {s.u_min, s.u_max}}};
  j["rms_u_v"] = s.u_rms;
  return j;
}

}  // namespace

nlohmann::json EstimatorStudy(const Rig& rig) {
  const std::vector<Case> cases = {{"fig6", "fig6", 1.0},
                                   {"fig7", "fig7", 1.0},
                                   {"fig7 x3 noise", "fig7", 3.0},
                                   {"fig7 x10 noise", "fig7", 10.0},
                                   {"fig7-literal", "fig7-literal", 1.0},
                                   {"fig8", "fig8", 1.0}};
  nlohmann::json out;
  out["estimators"] = nlohmann::json::array();
  for (EstimatorKind k : kKinds) out["estimators"].push_back(std::string(ToString(k)));
  std::vector<SimulationConfig> runs;
  for (const Case& c : cases) {
    Scenario s = PresetScenario(c.preset);
    ReplaceRig(s, rig);
    s.config.noise_variance *= c.noise_scale * c.noise_scale;
    for (EstimatorKind k : kKinds) {
      SimulationConfig cfg = s.config;
      cfg.controller.estimator = k;
      cfg.record = false;
      runs.push_back(cfg);
    }
  }
  const std::vector<SimulationResult> results = SimulateBatch(runs);
  out["cases"] = nlohmann::json::array();
  std::size_t i = 0;
  for (const Case& c : cases) {
    nlohmann::json j;
    j["case"] = c.name;
    j["preset"] = c.preset;
    j["noise_scale"] = c.noise_scale;
    const Eigen::Vector3d v = runs[i].noise_variance;
    j["noise_variance"] = {v[0], v[1], v[2]};
    for (EstimatorKind k : kKinds) j["results"][std::string(ToString(k))] = RunJson(results[i++]);
    out["cases"].push_back(j);
  }
  const nlohmann::json& fig7 = out["cases"][1]["results"];
  out["fig7_rms_u_ratio"] =
      fig7["kalman"]["rms_u_v"].get<double>() / fig7["filters"]["rms_u_v"].get<double>();

  // the basin along Fig 3's ray from upright, under roa's default criterion
  const State ray = (State() << 0, -0.3, 0.5, 0, 0, 0).finished();
  out["basin"]["ray"] = {ray[0], ray[1], ray[2], ray[3], ray[4], ray[5]};
  Criterion criterion;
  out["basin"]["criterion"] = criterion.Describe();
  for (EstimatorKind k : kKinds) {
    Scenario s = PresetScenario("fig3");
    ReplaceRig(s, rig);
    s.config.controller.estimator = k;
    const ReachSetup setup = PrepareReach(s, criterion, false);
    LocalExecutor exec(criterion, 0);
    RayOptions o;
    o.tolerance = 1e-2;
    const RayResult r = RayRadius(setup.base, ray, o, exec);
    out["basin"]["results"][std::string(ToString(k))] = {
        {"radius", r.radius}, {"upper", r.upper}, {"bounded", r.bounded}, {"runs", r.runs}};
  }
  return out;
}

std::string EstimatorStudyText(const nlohmann::json& j) {
  std::string t = fmt::format("{:<16} {:<8} {:>14} {:>14} {:>14} {:>14} {:>8}\n", "case",
                              "estimator", "x (mm)", "th1 (deg)", "th2 (deg)", "u (V)", "RMS u");
  const auto range = [](const nlohmann::json& r) {
    return fmt::format("{:.1f}..{:.1f}", r[0].get<double>(), r[1].get<double>());
  };
  for (const auto& c : j["cases"]) {
    for (const auto& name : j["estimators"]) {
      const auto& r = c["results"][name.get<std::string>()];
      const auto& g = r["ranges"];
      t += fmt::format(
          "{:<16} {:<8} {:>14} {:>14} {:>14} {:>14} {:>8.3f}{}\n", c["case"].get<std::string>(),
          name.get<std::string>(), range(g["x_mm"]), range(g["th1_deg"]), range(g["th2_deg"]),
          range(g["u_v"]), r["rms_u_v"].get<double>(),
          r["fell"].get<bool>() ? fmt::format("  fell at {:.3f} s", r["fell_at_s"].get<double>())
                                : std::string());
    }
  }
  t += fmt::format("Fig 7: the Kalman filter's RMS command is {:.2f} of the filters'.\n",
                   j["fig7_rms_u_ratio"].get<double>());
  t += "The basin along Fig 3's ray [0, -0.3, 0.5, 0, 0, 0] (the largest scale caught):";
  for (const auto& name : j["estimators"]) {
    const auto& b = j["basin"]["results"][name.get<std::string>()];
    t += fmt::format(" {} {:.3f}", name.get<std::string>(), b["radius"].get<double>());
  }
  t += "\n";
  return t;
}

}  // namespace cpdip::docs
