// cpdip study drive: which speed-mode drives make the paper's observations
// hold together (issue: "the rig as it was"). Over a grid of plausible speed
// gains, velocity-loop bandwidths and force limits of a 400 W servo through
// a belt: do the eq 31 gains balance the linear model, is Fig 3's first
// movement as printed and are the links caught, and how close are Fig 6's
// simulated ranges to the measured ones.

#include <fmt/format.h>

#include <cmath>
#include <iostream>
#include <limits>
#include <numbers>

#include "cpdip/control/analysis.hpp"
#include "cpdip/control/design.hpp"
#include "cpdip/core/units.hpp"
#include "cpdip/docs/format.hpp"
#include "cpdip/docs/simulation.hpp"
#include "cpdip/docs/study.hpp"
#include "cpdip/paper/paper.hpp"
#include "cpdip/paper/presets.hpp"

namespace cpdip::docs {
namespace {

double MovingMass(const Rig& r) { return r.cart.mass_kg + r.link1.mass_kg + r.link2.mass_kg; }

// the rig with the drive in speed mode: gain from the bandwidth of the loop
Rig WithSpeedDrive(Rig rig, double speed_per_volt, double bandwidth_hz, double force_limit_n) {
  rig.actuator.model = ActuatorModel::kSpeed;
  rig.actuator.speed_per_volt = speed_per_volt;
  rig.actuator.speed_loop_gain = SpeedLoopGainFor(rig, bandwidth_hz);
  rig.actuator.force_limit_n = force_limit_n;
  return rig;
}

}  // namespace

double SpeedLoopGainFor(const Rig& rig, double bandwidth_hz) {
  return std::max(
      1e-9, 2.0 * std::numbers::pi * bandwidth_hz * MovingMass(rig) - rig.cart.friction_n_s_per_m);
}
double SpeedLoopBandwidthHz(const Rig& rig) {
  return (rig.actuator.speed_loop_gain + rig.cart.friction_n_s_per_m) /
         (2.0 * std::numbers::pi * MovingMass(rig));
}

nlohmann::json DriveStudy(const Rig& base) {
  // 400 W through a belt: 0.05..0.5 m/s per V (0.5..5 m/s at 10 V), velocity
  // loops of 2..50 Hz, 25..400 N (a servo's continuous to peak force there)
  const std::vector<double> speeds = {0.05, 0.1, 0.2, 0.5};
  const std::vector<double> bandwidths = {2.0, 5.0, 10.0, 20.0, 50.0};
  const std::vector<double> limits = {25.0, 50.0, 100.0, 200.0, 400.0};
  struct Row {
    double spv, bw, limit;
    bool stable = false;
  };
  std::vector<Row> rows;
  std::vector<SimulationConfig> runs;
  const Eigen::MatrixXd k31 = paper::Eq31Gain();
  for (double spv : speeds) {
    for (double bw : bandwidths) {
      for (double limit : limits) {
        Row r{spv, bw, limit};
        const Rig rig = WithSpeedDrive(base, spv, bw, limit);
        const DesignModel m =
            WithDrive(MakeDesignModel(rig, "el"), rig.actuator, ActuatorModel::kSpeed);
        r.stable = ClosedLoopPoles(m.A, m.B, k31).front().value.real() < 0.0;
        rows.push_back(r);
        for (const char* preset : {"fig3", "fig6"}) {
          SimulationConfig c = Preset(preset);
          c.rig = rig;
          c.record = std::string(preset) == "fig3";
          if (c.record) c.duration_s = 2.0;
          runs.push_back(c);
        }
      }
    }
  }
  const std::vector<SimulationResult> results = SimulateBatch(runs, 0);
  const paper::Range pr[3] = {paper::kFig6CartMm, paper::kFig6Th1Deg, paper::kFig6Th2Deg};
  nlohmann::json out = nlohmann::json::array();
  int best = -1, holding = 0;
  double best_distance = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const SimulationResult& f3 = results[2 * i];
    const SimulationResult& f6 = results[2 * i + 1];
    const nlohmann::json first = FirstMovement(f3.trajectory, runs[2 * i].x0);
    const bool as_printed = !first.is_null() && first["as_paper"].get<bool>();
    const SimulationSummary& m = f6.summary;
    const double sim[3][2] = {{m.x_min * 1e3, m.x_max * 1e3},
                              {m.th1_min * kDegPerRad, m.th1_max * kDegPerRad},
                              {m.th2_min * kDegPerRad, m.th2_max * kDegPerRad}};
    // the ranges' distance from the measured ones, each in units of the
    // measured span, summed over x, th1, th2
    double distance = 0.0;
    for (int c = 0; c < 3; ++c) {
      distance += (std::abs(sim[c][0] - pr[c].min) + std::abs(sim[c][1] - pr[c].max)) /
                  (pr[c].max - pr[c].min);
    }
    const bool caught = !f3.fell;
    const bool all = rows[i].stable && as_printed && caught && !f6.fell;
    holding += all ? 1 : 0;
    if (all && distance < best_distance) {
      best_distance = distance;
      best = static_cast<int>(i);
    }
    out.push_back({{"speed_per_volt", rows[i].spv},
                   {"bandwidth_hz", rows[i].bw},
                   {"force_limit_n", rows[i].limit},
                   {"eq31_stable", rows[i].stable},
                   {"fig3_first_movement", first},
                   {"fig3_as_printed", as_printed},
                   {"fig3_caught", caught},
                   {"fig6_ranges",
                    {{"x_mm", {sim[0][0], sim[0][1]}},
                     {"th1_deg", {sim[1][0], sim[1][1]}},
                     {"th2_deg", {sim[2][0], sim[2][1]}},
                     {"fell", f6.fell},
                     {"distance", distance}}},
                   {"all_hold", all}});
  }
  return {{"rows", out},
          {"holding", holding},
          {"chosen", best >= 0 ? out[static_cast<std::size_t>(best)] : nlohmann::json(nullptr)},
          {"distance_measure",
           "sum over x, th1, th2 of (|min - measured min| + |max - measured max|) / measured span"},
          {"measured",
           {{"x_mm", {pr[0].min, pr[0].max}},
            {"th1_deg", {pr[1].min, pr[1].max}},
            {"th2_deg", {pr[2].min, pr[2].max}}}}};
}

std::string DriveStudySummary(const nlohmann::json& j) {
  const auto& rows = j["rows"];
  int stable = 0, printed = 0, caught = 0;
  for (const auto& r : rows) {
    stable += r["eq31_stable"].get<bool>() ? 1 : 0;
    printed += r["fig3_as_printed"].get<bool>() ? 1 : 0;
    caught += r["fig3_caught"].get<bool>() ? 1 : 0;
  }
  std::string s = fmt::format(
      "drive study (speed mode, {} drives: 0.05-0.5 m/s/V, 2-50 Hz, 25-400 N): eq 31 stable on {}, "
      "Fig 3's first movement as printed on {}, its links caught on {}; all of them and Fig 6 "
      "balanced on {}\n",
      rows.size(), stable, printed, caught, j["holding"].get<int>());
  if (j["chosen"].is_null()) {
    s += "  no drive of the grid makes the paper's observations hold together\n";
  } else {
    const auto& c = j["chosen"];
    const auto& r = c["fig6_ranges"];
    s += fmt::format(
        "  closest to Fig 6's measured ranges: {} m/s/V, {} Hz, {} N: x {:.1f}..{:.1f} mm, th1 "
        "{:.2f}..{:.2f} deg, th2 {:.2f}..{:.2f} deg (distance {:.2f})\n",
        c["speed_per_volt"].get<double>(), c["bandwidth_hz"].get<double>(),
        c["force_limit_n"].get<double>(), r["x_mm"][0].get<double>(), r["x_mm"][1].get<double>(),
        r["th1_deg"][0].get<double>(), r["th1_deg"][1].get<double>(), r["th2_deg"][0].get<double>(),
        r["th2_deg"][1].get<double>(), r["distance"].get<double>());
  }
  return s;
}

}  // namespace cpdip::docs
