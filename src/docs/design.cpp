#include "cpdip/docs/design.hpp"

#include <fmt/format.h>

#include <cmath>

#include "cpdip/docs/format.hpp"
#include "cpdip/numerics/spectral.hpp"

namespace cpdip::docs {
namespace {

nlohmann::json Optional(const std::optional<double>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}
std::optional<double> Db(const std::optional<double>& v) {
  return v ? std::optional<double>(20.0 * std::log10(*v)) : std::nullopt;
}
// a finite number, else null (the controllability condition is inf when rank < n)
std::optional<double> Finite(double v) {
  return std::isfinite(v) ? std::optional<double>(v) : std::nullopt;
}

}  // namespace

nlohmann::json PolesJson(const std::vector<Pole>& poles) {
  nlohmann::json j = nlohmann::json::array();
  for (const Pole& pole : poles) {
    j.push_back({{"re", pole.value.real()},
                 {"im", pole.value.imag()},
                 {"damping", pole.damping},
                 {"wn", pole.natural_frequency}});
  }
  return j;
}

nlohmann::json MarginsJson(const Margins& m) {
  return {{"closed_loop_stable", m.closed_loop_stable},
          {"gain_upper", Optional(m.gain_upper)},
          {"gain_upper_db", Optional(Db(m.gain_upper))},
          {"gain_lower", Optional(m.gain_lower)},
          {"gain_lower_db", Optional(Db(m.gain_lower))},
          {"phase_deg", Optional(m.phase_deg)},
          {"gain_crossover_rad_s", Optional(m.gain_crossover_rad_s)},
          {"phase_crossovers_rad_s", m.phase_crossovers_rad_s},
          {"min_return_difference", m.min_return_difference}};
}

nlohmann::json DesignJson(const DesignReport& r) {
  nlohmann::json j;
  j["model"] = r.model;
  j["discrete"] = r.discrete;
  j["ts"] = Optional(r.period_s);
  j["Q"] = ToJson(r.Q);
  j["R"] = r.R(0, 0);
  j["designed"] = r.designed;
  j["care_residual"] = Optional(r.riccati_relative_residual);  // the DARE's when discrete
  j["K"] = VectorJson(r.K.row(0).transpose());
  // the gain acting on the mechanical state [x, th1, th2, xd, th1d, th2d]
  j["K_mechanical"] = VectorJson(r.K_mechanical.transpose());
  j["P"] = r.P ? ToJson(*r.P) : nlohmann::json(nullptr);
  j["closed_loop_eigenvalues"] = PolesJson(r.closed_loop_poles);
  j["margins"] = MarginsJson(r.margins);
  const ControllabilityReport& c = r.controllability;
  j["controllability"] = {{"rank", c.rank},
                          {"condition", Optional(Finite(c.condition))},
                          {"pbh_min", c.pbh_min},
                          {"singular_values", VectorJson(c.singular_values)}};
  j["cost_to_go"] = {{"x0", VectorJson(r.x0)}, {"value", Optional(r.cost_to_go)}};
  if (r.drive_dynamics) {
    const DriveDynamicsLoop& d = *r.drive_dynamics;
    j["drive_dynamics"] = {{"lag_s", d.lag_s},
                           {"delay_periods", d.delay_periods},
                           {"delay_s", d.delay_periods * r.period_s.value_or(0.0)},
                           {"states", d.A.rows()},
                           {"closed_loop_eigenvalues", PolesJson(d.closed_loop_poles)},
                           {"spectral_radius", d.spectral_radius},
                           {"stable", d.spectral_radius < 1.0},
                           {"margins", MarginsJson(d.margins)}};
  }
  return j;
}

std::string DesignText(const DesignReport& r) {
  const auto list = [](const auto& v) {
    std::string s;
    for (Eigen::Index i = 0; i < v.size(); ++i) {
      s += fmt::format("{}{:.6g}", s.empty() ? "" : ", ", v(i));
    }
    return s;
  };
  const auto opt = [](const std::optional<double>& v, const char* unit, const char* none) {
    return v ? fmt::format("{:.6g}{}", *v, unit) : std::string(none);
  };
  std::string out;
  out +=
      fmt::format("{} on the {} model{}; u = -K x\n",
                  r.designed ? "LQR design" : "analysis of the given K", r.model,
                  r.discrete ? fmt::format(", discrete (zero-order hold, Ts = {} s)", *r.period_s)
                             : ", continuous");
  out += fmt::format("  K = [{}]\n", list(r.K.row(0)));
  if (r.model != "el") {
    out += fmt::format("  K on [x, th1, th2, xd, th1d, th2d] = [{}]\n", list(r.K_mechanical));
  }
  if (r.riccati_relative_residual) {
    out += fmt::format("  Riccati relative residual: {:.3g}\n", *r.riccati_relative_residual);
  }
  out += "  closed-loop eigenvalues (damping, natural frequency rad/s):\n";
  for (const Pole& p : r.closed_loop_poles) {
    out += fmt::format("    {:>28}   zeta {:>8.4f}   wn {:>10.4g}\n", ComplexText(p.value),
                       p.damping, p.natural_frequency);
  }
  const Margins& m = r.margins;
  out += fmt::format("  closed loop {}\n", m.closed_loop_stable ? "stable" : "UNSTABLE");
  out +=
      fmt::format("  gain margin: upper {}, lower {}\n", opt(Db(m.gain_upper), " dB", "unbounded"),
                  opt(Db(m.gain_lower), " dB", "none"));
  out += fmt::format("  phase margin: {} at {}\n", opt(m.phase_deg, " deg", "none"),
                     opt(m.gain_crossover_rad_s, " rad/s", "-"));
  out += fmt::format("  min |1 + L(jw)| = {:.4g}\n", m.min_return_difference);
  const ControllabilityReport& c = r.controllability;
  out += fmt::format("  controllability: rank {}, condition {}, PBH distance {:.3g}\n", c.rank,
                     opt(Finite(c.condition), "", "inf"), c.pbh_min);
  out += fmt::format("  cost-to-go x0' P x0 from x0 = [{}]: {}\n", list(r.x0),
                     opt(r.cost_to_go, "", "infinite (unstable)"));
  if (r.drive_dynamics) {
    const DriveDynamicsLoop& d = *r.drive_dynamics;
    const Margins& dm = d.margins;
    out += fmt::format(
        "  with the rig's drive ({} ms lag, {} period{} dead time; {} states): closed loop {}, "
        "largest |z| {:.6g}\n",
        1e3 * d.lag_s, d.delay_periods, d.delay_periods == 1 ? "" : "s", d.A.rows(),
        d.spectral_radius < 1.0 ? "stable" : "UNSTABLE", d.spectral_radius);
    out += fmt::format("    gain margin: upper {}, lower {}; phase margin: {} at {}\n",
                       opt(Db(dm.gain_upper), " dB", "unbounded"),
                       opt(Db(dm.gain_lower), " dB", "none"), opt(dm.phase_deg, " deg", "none"),
                       opt(dm.gain_crossover_rad_s, " rad/s", "-"));
  }
  return out;
}

}  // namespace cpdip::docs
