#include "lqr_report.hpp"

#include <fmt/format.h>

#include <Eigen/LU>
#include <cmath>

#include "cli_util.hpp"
#include "cpdip/control/analysis.hpp"
#include "cpdip/control/lqr.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/model/circuit.hpp"
#include "cpdip/numerics/linear_response.hpp"

namespace cpdip::cli {
namespace {

nlohmann::json Optional(const std::optional<double>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}
nlohmann::json Db(const std::optional<double>& v) {
  return v ? nlohmann::json(20.0 * std::log10(*v)) : nlohmann::json(nullptr);
}

}  // namespace

DesignModel MakeDesignModel(const Rig& rig, const std::string& name) {
  DesignModel m;
  m.name = name;
  if (name == "el") {
    const Linearization lin = EulerLagrangeModel(rig).Linearize(Equilibrium::kUpright);
    m.A = lin.A;
    m.B = lin.B;
    m.to_mechanical = Eigen::MatrixXd::Identity(6, 6);
  } else if (name == "paper-circuit") {
    const Circuit c = PaperCircuit(rig);
    m.A = c.A;
    m.B = c.B;
    m.to_mechanical = c.to_mechanical;
  } else if (name == "exact-circuit") {
    const Circuit c = ExactCircuit(EulerLagrangeModel(rig), Equilibrium::kUpright);
    m.A = c.A;
    m.B = c.B;
    m.to_mechanical = c.to_mechanical;
  } else {
    throw InputError(fmt::format(
        "--model {}: expected \"el\" (the Euler-Lagrange linearisation), \"paper-circuit\" (eqs "
        "22-23 as printed) or \"exact-circuit\"",
        name));
  }
  return m;
}

nlohmann::json DesignAndAnalyse(const DesignModel& model, const DesignRequest& rq) {
  const double ts = rq.discrete ? rq.period_s : 0.0;
  Eigen::MatrixXd a = model.A, b = model.B;
  if (rq.discrete) {
    const ZeroOrderHold d = DiscretizeZoh(model.A, model.B, rq.period_s);
    a = d.Phi;
    b = d.Gamma;
  }
  nlohmann::json j;
  j["model"] = model.name;
  j["discrete"] = rq.discrete;
  j["ts"] = rq.discrete ? nlohmann::json(rq.period_s) : nlohmann::json(nullptr);
  j["Q"] = ToJson(rq.Q);
  j["R"] = rq.R(0, 0);
  Eigen::MatrixXd k;
  std::optional<Eigen::MatrixXd> p;
  if (rq.given_gain) {
    k = *rq.given_gain;
    p = CostMatrixOfGain(a, b, k, rq.Q, rq.R, ts);
    j["designed"] = false;
    j["care_residual"] = nullptr;
  } else {
    const LqrResult r = rq.discrete ? DiscreteLqr(a, b, rq.Q, rq.R) : Lqr(a, b, rq.Q, rq.R);
    k = r.K;
    p = r.P;
    j["designed"] = true;
    j["care_residual"] = r.relative_residual;  // the DARE's when discrete
  }
  j["K"] = VectorJson(k.row(0).transpose());
  // the gain acting on the mechanical state [x, th1, th2, xd, th1d, th2d]
  j["K_mechanical"] = VectorJson((k * model.to_mechanical.inverse()).row(0).transpose());
  j["P"] = p ? ToJson(*p) : nlohmann::json(nullptr);
  nlohmann::json poles = nlohmann::json::array();
  for (const Pole& pole : ClosedLoopPoles(a, b, k, ts)) {
    poles.push_back({{"re", pole.value.real()},
                     {"im", pole.value.imag()},
                     {"damping", pole.damping},
                     {"wn", pole.natural_frequency}});
  }
  j["closed_loop_eigenvalues"] = poles;
  const Margins m = LoopMargins(a, b, k, ts);
  j["margins"] = {{"closed_loop_stable", m.closed_loop_stable},
                  {"gain_upper", Optional(m.gain_upper)},
                  {"gain_upper_db", Db(m.gain_upper)},
                  {"gain_lower", Optional(m.gain_lower)},
                  {"gain_lower_db", Db(m.gain_lower)},
                  {"phase_deg", Optional(m.phase_deg)},
                  {"gain_crossover_rad_s", Optional(m.gain_crossover_rad_s)},
                  {"phase_crossovers_rad_s", m.phase_crossovers_rad_s},
                  {"min_return_difference", m.min_return_difference}};
  const ControllabilityReport c = Controllability(a, b);
  j["controllability"] = {{"rank", c.rank},
                          {"condition", std::isfinite(c.condition) ? nlohmann::json(c.condition)
                                                                   : nlohmann::json(nullptr)},
                          {"pbh_min", c.pbh_min},
                          {"singular_values", VectorJson(c.singular_values)}};
  j["cost_to_go"] = {
      {"x0", VectorJson(rq.x0)},
      {"value", p ? nlohmann::json(rq.x0.dot(*p * rq.x0)) : nlohmann::json(nullptr)}};
  return j;
}

std::string DesignText(const nlohmann::json& j) {
  const auto list = [](const nlohmann::json& v) {
    std::string s;
    for (const auto& x : v) s += fmt::format("{}{:.6g}", s.empty() ? "" : ", ", x.get<double>());
    return s;
  };
  const auto opt = [](const nlohmann::json& v, const char* unit, const char* none) {
    return v.is_null() ? std::string(none) : fmt::format("{:.6g}{}", v.get<double>(), unit);
  };
  std::string out;
  out += fmt::format(
      "{} on the {} model{}; u = -K x\n",
      j["designed"].get<bool>() ? "LQR design" : "analysis of the given K",
      j["model"].get<std::string>(),
      j["discrete"].get<bool>()
          ? fmt::format(", discrete (zero-order hold, Ts = {} s)", j["ts"].get<double>())
          : ", continuous");
  out += fmt::format("  K = [{}]\n", list(j["K"]));
  if (j["model"] != "el")
    out += fmt::format("  K on [x, th1, th2, xd, th1d, th2d] = [{}]\n", list(j["K_mechanical"]));
  if (!j["care_residual"].is_null()) {
    out += fmt::format("  Riccati relative residual: {:.3g}\n", j["care_residual"].get<double>());
  }
  out += "  closed-loop eigenvalues (damping, natural frequency rad/s):\n";
  for (const auto& p : j["closed_loop_eigenvalues"]) {
    out += fmt::format("    {:>28}   zeta {:>8.4f}   wn {:>10.4g}\n",
                       ComplexText({p["re"].get<double>(), p["im"].get<double>()}),
                       p["damping"].get<double>(), p["wn"].get<double>());
  }
  const auto& m = j["margins"];
  out += fmt::format("  closed loop {}\n",
                     m["closed_loop_stable"].get<bool>() ? "stable" : "UNSTABLE");
  out += fmt::format("  gain margin: upper {}, lower {}\n",
                     opt(m["gain_upper_db"], " dB", "unbounded"),
                     opt(m["gain_lower_db"], " dB", "none"));
  out += fmt::format("  phase margin: {} at {}\n", opt(m["phase_deg"], " deg", "none"),
                     opt(m["gain_crossover_rad_s"], " rad/s", "-"));
  out += fmt::format("  min |1 + L(jw)| = {:.4g}\n", m["min_return_difference"].get<double>());
  const auto& c = j["controllability"];
  out +=
      fmt::format("  controllability: rank {}, condition {}, PBH distance {:.3g}\n",
                  c["rank"].get<int>(), opt(c["condition"], "", "inf"), c["pbh_min"].get<double>());
  out += fmt::format("  cost-to-go x0' P x0 from x0 = [{}]: {}\n", list(j["cost_to_go"]["x0"]),
                     opt(j["cost_to_go"]["value"], "", "infinite (unstable)"));
  return out;
}

}  // namespace cpdip::cli
