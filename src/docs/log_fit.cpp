#include "cpdip/docs/log_fit.hpp"

#include <fmt/format.h>

#include <cmath>
#include <limits>

#include "cpdip/control/design.hpp"
#include "cpdip/core/units.hpp"
#include "cpdip/docs/simulation.hpp"
#include "cpdip/paper/paper.hpp"
#include "cpdip/sim/simulator.hpp"

namespace cpdip::docs {

namespace {
nlohmann::json Channels(const Eigen::Vector3d& v) {
  return {{"x", v[0]}, {"th1", v[1]}, {"th2", v[2]}};
}
std::vector<std::string> ContinuousKeys(const LogFit& fit) {
  std::vector<std::string> k;
  for (const FittedKey& f : fit.fitted) {
    if (f.key != "actuator.delay_s") k.push_back(f.key);
  }
  return k;
}
}  // namespace

nlohmann::json LogFitJson(const LogFit& fit, const std::string& source, std::size_t skipped) {
  nlohmann::json fitted = nlohmann::json::object();
  for (const FittedKey& f : fit.fitted) {
    fitted[f.key] = {{"value", f.value},
                     {"ci95", {f.ci95_lo, f.ci95_hi}},
                     {"at_bound", f.at_bound},
                     {"start", f.start},
                     {"std_error", f.std_error}};
  }
  nlohmann::json matrix = nlohmann::json::array();
  for (Eigen::Index a = 0; a < fit.correlation.rows(); ++a) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index b = 0; b < fit.correlation.cols(); ++b) row.push_back(fit.correlation(a, b));
    matrix.push_back(row);
  }
  nlohmann::json pairs = nlohmann::json::array();
  for (const auto& [a, b] : fit.indistinguishable) pairs.push_back({a, b});
  nlohmann::json scan = nlohmann::json::array();
  for (std::size_t d = 0; d < fit.delay_costs.size(); ++d) {
    // (a delay the scan's walk did not reach: left out)
    if (std::isfinite(fit.delay_costs[d]))
      scan.push_back({{"periods", d}, {"cost", fit.delay_costs[d]}});
  }
  return {{"fitted", fitted},
          {"correlation", {{"keys", ContinuousKeys(fit)}, {"matrix", matrix}}},
          {"indistinguishable", pairs},
          {"residual_rms", Channels(fit.residual_rms)},
          {"residual_lag1", Channels(fit.residual_lag1)},
          {"interval_inflation", fit.interval_inflation},
          {"periods", fit.periods},
          {"windows", fit.windows},
          {"iterations", fit.iterations},
          {"converged", fit.converged},
          {"delay_scan", scan},
          {"method", fit.method},
          {"source", source},
          {"skipped_periods", skipped}};
}

std::string LogFitText(const LogFit& fit, const std::string& source, std::size_t skipped) {
  std::string t = fmt::format(
      "fitted to {}: {} periods in {} windows{}\n", source, fit.periods, fit.windows,
      skipped > 0 ? fmt::format(" ({} periods outside the loop's run left out)", skipped) : "");
  for (const FittedKey& f : fit.fitted) {
    if (f.key == "actuator.delay_s") {
      t += fmt::format(
          "  {:<26} {:.6g}  95% [{:.6g}, {:.6g}]  (whole periods, scanned; from {:.6g})\n", f.key,
          f.value, f.ci95_lo, f.ci95_hi, f.start);
    } else {
      t += fmt::format("  {:<26} {:.6g}  95% [{:.6g}, {:.6g}]  (from {:.6g}{})\n", f.key, f.value,
                       f.ci95_lo, f.ci95_hi, f.start, f.at_bound ? "; at its lower bound" : "");
    }
  }
  t += fmt::format("residual RMS: x {:.3g} m, th1 {:.3g} rad, th2 {:.3g} rad\n",
                   fit.residual_rms[0], fit.residual_rms[1], fit.residual_rms[2]);
  t += fmt::format(
      "residuals' autocorrelation at one period: {:.2f}, {:.2f}, {:.2f} (0 when white): the "
      "intervals widened x{:.2f} for it\n",
      fit.residual_lag1[0], fit.residual_lag1[1], fit.residual_lag1[2], fit.interval_inflation);
  for (const auto& [a, b] : fit.indistinguishable) {
    t += fmt::format("{} and {}: correlated past 0.99, this run cannot tell them apart\n", a, b);
  }
  if (!fit.converged) t += "the solver stopped at its iteration limit before converging\n";
  t += fmt::format("method: {}\n", fit.method);
  return t;
}

std::string LogFitAssumption(const LogFit& fit, const std::string& source) {
  std::vector<std::string> keys;
  for (const FittedKey& f : fit.fitted) keys.push_back(fmt::format("{} = {:.6g}", f.key, f.value));
  return fmt::format(
      "identified from {} ({} periods): {}; by cpdip identify's multiple shooting "
      "over {} windows (docs/identification.md)",
      source, fit.periods, fmt::join(keys, ", "), fit.windows);
}

nlohmann::json CalibrationJson(const Scenario& sc, const std::string& scenario_file,
                               const RunRecord& run, const Rig& start, const Rig& fitted) {
  const double duration = static_cast<double>(run.size()) * run.period_s;
  nlohmann::json logged;
  {
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
    Eigen::Vector3d hi = -lo;
    for (std::size_t k = 0; k < run.size(); ++k) {
      if (!run.Fresh(k)) continue;
      lo = lo.cwiseMin(run.measured[k]);
      hi = hi.cwiseMax(run.measured[k]);
    }
    logged = {{"x_mm", {lo[0] * 1e3, hi[0] * 1e3}},
              {"th1_deg", {lo[1] * kDegPerRad, hi[1] * kDegPerRad}},
              {"th2_deg", {lo[2] * kDegPerRad, hi[2] * kDegPerRad}}};
  }
  nlohmann::json out = {{"scenario", scenario_file}, {"duration_s", duration}};
  out["ranges"]["logged"] = logged;
  for (const auto& [name, rig] :
       {std::pair<const char*, const Rig*>{"start", &start}, {"fitted", &fitted}}) {
    Scenario on = sc;
    on.config.rig = *rig;  // the plant; the controller stays the run's
    const SimulationResult r = Simulate(on.config);
    nlohmann::json ranges = docs::SummaryJson(on, r)["ranges"];
    ranges.erase("u_v");
    out["ranges"][name] = ranges;
    out["fell"][name] = r.fell;
    for (const char* ch : {"x_mm", "th1_deg", "th2_deg"}) {
      const double w = ranges[ch][1].get<double>() - ranges[ch][0].get<double>();
      const double wl = logged[ch][1].get<double>() - logged[ch][0].get<double>();
      out["width_error"][name][ch] = wl > 0.0 ? (w - wl) / wl : 0.0;
    }
  }
  const auto gain = [&](const Rig& rig) {
    const Eigen::Matrix<double, 1, 6> K =
        DesignGain(rig, "el", paper::Q(), Eigen::MatrixXd::Constant(1, 1, paper::kR), true,
                   sc.config.controller.period_s, rig.actuator.model);
    return std::vector<double>(K.data(), K.data() + 6);
  };
  out["gain"] = {
      {"fitted", gain(fitted)},
      {"start", gain(start)},
      {"design", fmt::format("LQR on the Euler-Lagrange linearisation with the drive folded in, "
                             "the paper's Q and R, sampled at {} s (cpdip lqr --params FITTED "
                             "--discrete --actuator {}); the drive's lag and dead time left out "
                             "of the design, in the loop on the fitted rig",
                             sc.config.controller.period_s,
                             fitted.actuator.model == ActuatorModel::kSpeed ? "speed" : "force")}};
  // each gain in the sampled loop on the fitted rig with its drive's lag and
  // dead time (what `cpdip lqr --params FITTED --discrete --gain K` says)
  const double ts = sc.config.controller.period_s;
  const DesignModel m =
      WithDrive(MakeDesignModel(fitted, "el"), fitted.actuator, fitted.actuator.model);
  const int delay = static_cast<int>(std::llround(fitted.actuator.delay_s / ts));
  for (const char* which : {"fitted", "start"}) {
    const std::vector<double> k = out["gain"][which].get<std::vector<double>>();
    const DriveDynamicsLoop d =
        SampledLoopWithDrive(m.A, m.B, Eigen::Map<const Eigen::MatrixXd>(k.data(), 1, 6),
                             fitted.actuator.lag_s, delay, ts);
    nlohmann::json loop = {{"stable", d.spectral_radius < 1.0},
                           {"spectral_radius", d.spectral_radius}};
    loop["phase_margin_deg"] =
        d.margins.phase_deg ? nlohmann::json(*d.margins.phase_deg) : nlohmann::json(nullptr);
    loop["gain_margin_upper"] =
        d.margins.gain_upper ? nlohmann::json(*d.margins.gain_upper) : nlohmann::json(nullptr);
    out["gain"]["on_the_fitted_rig"][which] = loop;
  }
  return out;
}

std::string CalibrationText(const nlohmann::json& c) {
  std::string t = fmt::format("the run's ranges, logged and simulated ({}, {} s):\n",
                              c["scenario"].get<std::string>(), c["duration_s"].get<double>());
  t += fmt::format("  {:<8} {:>22} {:>30} {:>30}\n", "", "logged", "on the start rig",
                   "on the fitted rig");
  for (const char* ch : {"x_mm", "th1_deg", "th2_deg"}) {
    const auto cell = [&](const char* which) {
      const auto& r = c["ranges"][which][ch];
      std::string s = fmt::format("[{:.4g}, {:.4g}]", r[0].get<double>(), r[1].get<double>());
      if (std::string(which) != "logged") {
        s += fmt::format(" ({:+.1f}%)", 100.0 * c["width_error"][which][ch].get<double>());
      }
      return s;
    };
    t += fmt::format("  {:<8} {:>22} {:>30} {:>30}\n", ch, cell("logged"), cell("start"),
                     cell("fitted"));
  }
  t += "  (in brackets: the range's width against the logged)\n";
  const auto k = [](const nlohmann::json& v) {
    std::string s;
    for (const auto& e : v) s += fmt::format("{}{:.5g}", s.empty() ? "" : ", ", e.get<double>());
    return "[" + s + "]";
  };
  t += fmt::format("gain on the fitted rig: K = {}\n  (on the start rig: {}; {})\n",
                   k(c["gain"]["fitted"]), k(c["gain"]["start"]),
                   c["gain"]["design"].get<std::string>());
  for (const char* which : {"fitted", "start"}) {
    const auto& l = c["gain"]["on_the_fitted_rig"][which];
    t += fmt::format(
        "  the {} rig's gain in the loop on the fitted rig, its drive's lag and dead "
        "time in it: {} (largest |z| {:.6g}), phase margin {}\n",
        which, l["stable"].get<bool>() ? "stable" : "UNSTABLE", l["spectral_radius"].get<double>(),
        l["phase_margin_deg"].is_null()
            ? std::string("none")
            : fmt::format("{:.1f} deg", l["phase_margin_deg"].get<double>()));
  }
  return t;
}

}  // namespace cpdip::docs
