#include "cpdip/docs/identification.hpp"

#include <fmt/format.h>

namespace cpdip::docs {

nlohmann::json FitJson(const PendulumFit& f, const PendulumFitOptions& o) {
  const auto ci = [](const std::array<double, 2>& c) { return nlohmann::json{c[0], c[1]}; };
  return {{"J", f.J},
          {"b", f.b},
          {"J_ci", ci(f.J_ci)},
          {"b_ci", ci(f.b_ci)},
          {"rms_residual_rad", f.rms_residual_rad},
          {"iterations", f.iterations},
          {"theta0_rad", f.theta0_rad},
          {"omega0_rad_s", f.omega0_rad_s},
          {"theta0_ci", ci(f.theta0_ci)},
          {"omega0_ci", ci(f.omega0_ci)},
          {"offset_rad", f.offset_rad},
          {"offset_ci", ci(f.offset_ci)},
          {"natural_frequency_rad_s", f.natural_frequency_rad_s},
          {"decay_rate_per_s", f.decay_rate_per_s},
          {"first_guess",
           {{"natural_frequency_rad_s", f.guess_frequency_rad_s},
            {"decay_rate_per_s", f.guess_decay_rate_per_s}}},
          {"converged", f.converged},
          {"rk4_substeps_per_sample", f.substeps},
          {"mass_kg", o.mass_kg},
          {"com_m", o.com_m},
          {"gravity_m_per_s2", o.gravity_m_per_s2},
          {"confidence", "95%, linearised at the optimum (residual variance x sensitivity)"}};
}

std::string FitText(const PendulumFit& f, const PendulumFitOptions& o) {
  std::string s = fmt::format(
      "eq 24 with m = {:.6g} kg, lc = {:.6g} m, g = {:.6g} m/s^2; Nelder-Mead (NLopt), {} "
      "evaluations{}\n",
      o.mass_kg, o.com_m, o.gravity_m_per_s2, f.iterations,
      f.converged ? "" : " (stopped at the evaluation limit: not converged)");
  const auto row = [&](const char* name, double v, const std::array<double, 2>& c,
                       const char* unit) {
    s += fmt::format("  {:<7} = {:<12.6g} 95% {:.6g} .. {:.6g} {}\n", name, v, c[0], c[1], unit);
  };
  row("J", f.J, f.J_ci, "kg m^2");
  row("b", f.b, f.b_ci, "N m s/rad");
  row("theta0", f.theta0_rad, f.theta0_ci, "rad (at the first sample)");
  row("omega0", f.omega0_rad_s, f.omega0_ci, "rad/s");
  row("offset", f.offset_rad, f.offset_ci, "rad (the record's zero error)");
  s += fmt::format(
      "  natural frequency {:.6g} rad/s, decay rate b/J {:.4g} 1/s (first guess {:.6g}, {:.4g})\n"
      "  residual RMS {:.3g} rad\n",
      f.natural_frequency_rad_s, f.decay_rate_per_s, f.guess_frequency_rad_s,
      f.guess_decay_rate_per_s, f.rms_residual_rad);
  return s;
}

}  // namespace cpdip::docs
