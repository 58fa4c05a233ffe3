#include "cpdip/docs/log_fit.hpp"

#include <fmt/format.h>

#include <cmath>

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

}  // namespace cpdip::docs
