#include "cpdip/docs/log_fit.hpp"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <random>

#include "cpdip/control/design.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/core/schema.hpp"
#include "cpdip/core/units.hpp"
#include "cpdip/docs/simulation.hpp"
#include "cpdip/model/rig.hpp"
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

double CalibrationDuration(const RunRecord& run) {
  return run.size() == 0 ? 0.0 : run.t_s.back() + run.period_s;
}

namespace {

// a run's readings over a stretch: each channel's range and RMS
struct Readings {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = -Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d sum_sq = Eigen::Vector3d::Zero();
  double n = 0.0;
  void Add(const Eigen::Vector3d& m) {
    lo = lo.cwiseMin(m);
    hi = hi.cwiseMax(m);
    sum_sq += m.cwiseProduct(m);
    n += 1.0;
  }
  // x in mm, the angles in degrees
  static Eigen::Vector3d Shown(const Eigen::Vector3d& v) {
    return {v[0] * 1e3, v[1] * kDegPerRad, v[2] * kDegPerRad};
  }
  Eigen::Vector3d Width() const { return Shown(hi - lo); }
  Eigen::Vector3d Rms() const { return Shown((sum_sq / std::max(1.0, n)).cwiseSqrt()); }
  nlohmann::json RangesJson() const {
    const Eigen::Vector3d l = Shown(lo), h = Shown(hi);
    return {{"x_mm", {l[0], h[0]}}, {"th1_deg", {l[1], h[1]}}, {"th2_deg", {l[2], h[2]}}};
  }
};

constexpr std::array<const char*, 3> kChannels = {"x_mm", "th1_deg", "th2_deg"};

nlohmann::json ChannelsJson(const Eigen::Vector3d& v) {
  return {{kChannels[0], v[0]}, {kChannels[1], v[1]}, {kChannels[2], v[2]}};
}

// the rig `base` with the fit's continuous keys drawn from their joint
// normal distribution (each key's std error, the fit's correlation),
// each kept at least half its fitted value (the keys are positive
// quantities; the floor binds only on a key the run hardly tells)
std::vector<Rig> DrawnRigs(const LogFit& fit, const Rig& base, int n, std::uint64_t seed) {
  std::vector<const FittedKey*> keys;
  for (const FittedKey& f : fit.fitted) {
    if (f.key != "actuator.delay_s") keys.push_back(&f);
  }
  const auto m = static_cast<Eigen::Index>(keys.size());
  std::vector<Rig> out;
  if (m == 0 || fit.correlation.rows() != m) return out;
  Eigen::MatrixXd cov(m, m);
  for (Eigen::Index a = 0; a < m; ++a) {
    for (Eigen::Index b = 0; b < m; ++b) {
      cov(a, b) = keys[static_cast<std::size_t>(a)]->std_error *
                  keys[static_cast<std::size_t>(b)]->std_error * fit.correlation(a, b);
    }
  }
  // a square root of the covariance that a nearly singular one (two keys
  // the run cannot tell apart) does not break
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(cov);
  const Eigen::MatrixXd root =
      eig.eigenvectors() * eig.eigenvalues().cwiseMax(0.0).cwiseSqrt().asDiagonal();
  std::vector<const FieldSpec*> fields;
  for (const FittedKey* k : keys) {
    const FieldSpec* found = FindNumberField(k->key);
    if (found == nullptr || found->set == nullptr) return out;
    fields.push_back(found);
  }
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  for (int i = 0; i < n; ++i) {
    Eigen::VectorXd z(m);
    for (Eigen::Index a = 0; a < m; ++a) z[a] = normal(rng);
    const Eigen::VectorXd d = root * z;
    Rig r = base;
    for (Eigen::Index a = 0; a < m; ++a) {
      const FittedKey& k = *keys[static_cast<std::size_t>(a)];
      const FieldSpec& field = *fields[static_cast<std::size_t>(a)];
      // (a draw outside what a rig file may hold keeps the fitted value)
      const double v = std::max(k.value + d[a], 0.5 * k.value);
      field.set(r, FieldValue(InRange(field, v) ? v : k.value));
    }
    out.push_back(std::move(r));
  }
  return out;
}

}  // namespace

nlohmann::json CalibrationJson(const Scenario& sc, const std::string& scenario_file,
                               const RunRecord& run, const Rig& start, const LogFit& fit) {
  if (run.size() < 2) throw InputError(fmt::format("{}: fewer than two periods", run.source));
  const Rig& fitted = fit.rig;
  const double ts = run.period_s;
  if (std::abs(ts - sc.config.controller.period_s) > 1e-9 * ts) {
    throw InputError(
        fmt::format("{}: the log's period is {} s, the scenario {}'s {} s: give the run's scenario",
                    run.source, ts, scenario_file, sc.config.controller.period_s));
  }
  // the logged stretch on the run's clock, in whole periods: the simulation
  // starts at t = 0 as the run did (its excitation timed on that clock) and
  // its ranges are taken over the same periods, of the same signals (the
  // encoders' readings, quantised as the rig's are), so that a simulation of
  // the run on its own rig gives the logged ranges
  const auto index = [ts](double t) { return static_cast<long>(std::llround(t / ts)); };
  const long first = index(run.t_s.front()), last = index(run.t_s.back());
  const double duration = CalibrationDuration(run);
  Readings logged;
  for (std::size_t k = 0; k < run.size(); ++k) {
    if (run.Fresh(k)) logged.Add(run.measured[k]);
  }
  if (logged.n == 0.0) {
    throw InputError(fmt::format("{}: no period of the run has a fresh reading", run.source));
  }
  nlohmann::json out = {{"scenario", scenario_file},
                        {"duration_s", static_cast<double>(last - first + 1) * ts},
                        {"window_s", {static_cast<double>(first) * ts, duration}}};
  out["ranges"]["logged"] = logged.RangesJson();
  out["rms"]["logged"] = ChannelsJson(logged.Rms());
  // the start rig, the fitted one, and rigs drawn from the fit's intervals:
  // a range is a peak, and a closed loop's peaks move with changes of the
  // rig far inside what a fit can tell (the encoders' counts make the
  // command chatter), so the draws show how far the prediction itself moves
  const std::vector<Rig> drawn = DrawnRigs(fit, fitted, kCalibrationDraws, 1);
  std::vector<SimulationConfig> configs;
  for (const Rig* rig : {&start, &fitted}) {
    configs.push_back(sc.config);
    configs.back().rig = *rig;
  }
  for (const Rig& rig : drawn) {
    configs.push_back(sc.config);
    configs.back().rig = rig;
  }
  for (SimulationConfig& c : configs) {
    // the plant replaced; the controller stays the run's
    c.duration_s = std::max(c.duration_s, duration);
    c.record = true;
  }
  const std::vector<SimulationResult> results = SimulateBatch(configs, 2);
  std::vector<std::optional<Readings>> predicted;
  for (const SimulationResult& r : results) {
    Readings p;
    for (const Sample& s : r.trajectory) {
      const long k = index(s.t);
      if (k >= first && k <= last) p.Add(s.measured);
    }
    // (none: a simulation that fell before the logged stretch began)
    predicted.push_back(p.n > 0.0 ? std::optional<Readings>(p) : std::nullopt);
  }
  const Eigen::Vector3d wl = logged.Width(), rl = logged.Rms();
  const auto relative = [](const Eigen::Vector3d& v, const Eigen::Vector3d& of) {
    Eigen::Vector3d e;
    for (int c = 0; c < 3; ++c) e[c] = of[c] > 0.0 ? (v[c] - of[c]) / of[c] : 0.0;
    return ChannelsJson(e);
  };
  for (std::size_t i = 0; i < 2; ++i) {
    const char* name = i == 0 ? "start" : "fitted";
    out["fell"][name] = results[i].fell;
    if (!predicted[i]) {
      for (const char* key : {"ranges", "rms", "width_error", "rms_error"})
        out[key][name] = nullptr;
      continue;
    }
    out["ranges"][name] = predicted[i]->RangesJson();
    out["rms"][name] = ChannelsJson(predicted[i]->Rms());
    out["width_error"][name] = relative(predicted[i]->Width(), wl);
    out["rms_error"][name] = relative(predicted[i]->Rms(), rl);
  }
  {
    // the fitted rig's and the draws' predictions, each channel's least and most
    Eigen::Vector3d wlo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
    Eigen::Vector3d whi = -wlo, rlo = wlo, rhi = -wlo;
    int n = 0, fell = 0;
    for (std::size_t i = 1; i < predicted.size(); ++i) {
      if (i >= 2) fell += results[i].fell ? 1 : 0;
      if (!predicted[i]) continue;
      ++n;
      wlo = wlo.cwiseMin(predicted[i]->Width());
      whi = whi.cwiseMax(predicted[i]->Width());
      rlo = rlo.cwiseMin(predicted[i]->Rms());
      rhi = rhi.cwiseMax(predicted[i]->Rms());
    }
    nlohmann::json spread = {{"draws", drawn.size()}, {"fell", fell}};
    for (int c = 0; c < 3; ++c) {
      const char* ch = kChannels[static_cast<std::size_t>(c)];
      spread["width"][ch] = n > 0 ? nlohmann::json({wlo[c], whi[c]}) : nlohmann::json(nullptr);
      spread["width_error"][ch] =
          n > 0 && wl[c] > 0.0
              ? nlohmann::json({(wlo[c] - wl[c]) / wl[c], (whi[c] - wl[c]) / wl[c]})
              : nlohmann::json(nullptr);
      spread["rms"][ch] = n > 0 ? nlohmann::json({rlo[c], rhi[c]}) : nlohmann::json(nullptr);
    }
    out["spread"] = spread;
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
  const DesignModel m =
      WithDrive(MakeDesignModel(fitted, "el"), fitted.actuator, fitted.actuator.model);
  const double design_ts = sc.config.controller.period_s;
  const int delay = static_cast<int>(std::llround(fitted.actuator.delay_s / design_ts));
  for (const char* which : {"fitted", "start"}) {
    const std::vector<double> k = out["gain"][which].get<std::vector<double>>();
    const DriveDynamicsLoop d =
        SampledLoopWithDrive(m.A, m.B, Eigen::Map<const Eigen::MatrixXd>(k.data(), 1, 6),
                             fitted.actuator.lag_s, delay, design_ts);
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
  std::string t = fmt::format(
      "the run's ranges, logged and simulated ({}, {} s, the encoders' readings over {} .. {} s "
      "of the run):\n",
      c["scenario"].get<std::string>(), c["duration_s"].get<double>(),
      c["window_s"][0].get<double>(), c["window_s"][1].get<double>());
  t += fmt::format("  {:<8} {:>22} {:>30} {:>30}\n", "", "logged", "on the start rig",
                   "on the fitted rig");
  for (const char* ch : {"x_mm", "th1_deg", "th2_deg"}) {
    const auto cell = [&](const char* which) {
      const auto& r = c["ranges"][which][ch];
      if (r.is_null()) return std::string("fell before it");
      std::string s = fmt::format("[{:.4g}, {:.4g}]", r[0].get<double>(), r[1].get<double>());
      if (std::string(which) != "logged") {
        s += fmt::format(" ({:+.1f}%)", 100.0 * c["width_error"][which][ch].get<double>());
      }
      return s;
    };
    const auto rms = [&](const char* which) {
      const auto& r = c["rms"][which];
      if (r.is_null()) return std::string("-");
      std::string s = fmt::format("{:.4g}", r[ch].get<double>());
      if (std::string(which) != "logged") {
        s += fmt::format(" ({:+.1f}%)", 100.0 * c["rms_error"][which][ch].get<double>());
      }
      return s;
    };
    t += fmt::format("  {:<8} {:>22} {:>30} {:>30}\n", ch, cell("logged"), cell("start"),
                     cell("fitted"));
    t += fmt::format("  {:<8} {:>22} {:>30} {:>30}\n", "  RMS", rms("logged"), rms("start"),
                     rms("fitted"));
  }
  t += "  (in brackets: the range's width, and the RMS, against the logged)\n";
  const nlohmann::json& sp = c["spread"];
  if (sp["draws"].get<int>() > 0 && !sp["width_error"]["x_mm"].is_null()) {
    t +=
        fmt::format("  on the fitted rig and {} rigs drawn from the fit's intervals{}, the widths:",
                    sp["draws"].get<int>(),
                    sp["fell"].get<int>() > 0 ? fmt::format(" ({} fell)", sp["fell"].get<int>())
                                              : std::string());
    for (const char* ch : kChannels) {
      t +=
          fmt::format(" {} {:+.1f} .. {:+.1f}%", ch, 100.0 * sp["width_error"][ch][0].get<double>(),
                      100.0 * sp["width_error"][ch][1].get<double>());
    }
    t += "\n  (a range is a peak: the loop's peaks move with changes of the rig a fit cannot "
         "tell)\n";
  }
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
