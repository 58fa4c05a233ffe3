#include "cpdip/docs/kalman.hpp"

#include <fmt/format.h>

#include <cmath>

#include "cpdip/core/error.hpp"
#include "cpdip/docs/design.hpp"
#include "cpdip/docs/format.hpp"
#include "cpdip/paper/paper.hpp"
#include "cpdip/paper/presets.hpp"

namespace cpdip::docs {

namespace {

template <int N>
void CheckNoise(const Eigen::Matrix<double, N, 1>& v, const char* option, bool positive) {
  for (int i = 0; i < N; ++i) {
    if (!std::isfinite(v[i]) || v[i] < 0.0 || (positive && !(v[i] > 0.0))) {
      throw InputError(fmt::format(
          "{} item {} = {}: expected a finite variance {} (SI units squared)", option, i + 1, v[i],
          positive ? "> 0 (every measurement is noisy: V must be positive definite)" : ">= 0"));
    }
  }
}

std::vector<double> Moduli(const std::vector<Pole>& poles) {
  std::vector<double> m;
  for (const Pole& p : poles) m.push_back(std::abs(p.value));
  return m;
}

nlohmann::json Ratio(const std::optional<double>& lqg, const std::optional<double>& lqr) {
  if (!lqg || !lqr || *lqr == 0.0) return nullptr;
  return *lqg / *lqr;
}

}  // namespace

KalmanOutcome DesignKalmanFor(const KalmanRequest& rq) {
  if (!(rq.period_s > 0.0 && rq.period_s <= 1.0)) {
    throw InputError(
        fmt::format("--ts {} s: expected a finite sample period > 0 and <= 1 s", rq.period_s));
  }
  KalmanOutcome out;
  Eigen::Matrix<double, 6, 1> w = DefaultProcessNoise(rq.period_s);
  if (rq.process_noise) {
    CheckNoise<6>(*rq.process_noise, "--process-noise", false);
    w = *rq.process_noise;
    out.assumptions.push_back("W: from --process-noise");
  } else {
    out.assumptions.push_back(fmt::format(
        "W: the default, unmodelled accelerations of 1 m/s^2 (cart) and 10 rad/s^2 (joints) "
        "held over a period: diag({:.3g}, {:.3g}, {:.3g}, {:.3g}, {:.3g}, {:.3g})",
        w[0], w[1], w[2], w[3], w[4], w[5]));
  }
  const Eigen::Vector3d fig7(1e-6, paper::kFig7LinkNoiseVariance, paper::kFig7LinkNoiseVariance);
  Eigen::Vector3d v = DefaultMeasurementNoise(rq.rig, fig7);
  if (rq.measurement_noise) {
    CheckNoise<3>(*rq.measurement_noise, "--measurement-noise", true);
    v = *rq.measurement_noise;
    out.assumptions.push_back("V: from --measurement-noise");
  } else {
    out.assumptions.push_back(fmt::format(
        "V: Fig 7's noise (1e-6 m^2 on the cart, docs/paper.md; 1e-5 rad^2 on the links) plus "
        "each encoder's quantisation, resolution^2 / 12: diag({:.3g}, {:.3g}, {:.3g})",
        v[0], v[1], v[2]));
  }
  const SampledModel m = SampledUprightModel(rq.rig, rq.period_s);
  out.filter = DiscreteKalman(m.Ad, m.Bd, m.C, w.asDiagonal(), v.asDiagonal(), rq.period_s);
  if (rq.gain) {
    if (!rq.gain->allFinite()) throw InputError("--gain: expected six finite numbers");
    out.K = *rq.gain;
    out.assumptions.push_back("K: from --gain");
  } else {
    out.K = paper::Eq31Gain();
    out.assumptions.push_back("K: the paper's eq 31");
  }
  out.lqg = AnalyseLqg(out.filter, out.K);
  return out;
}

nlohmann::json KalmanJson(const KalmanOutcome& o) {
  const KalmanDesign& f = o.filter;
  nlohmann::json j;
  j["ts"] = f.period_s;
  j["Ad"] = ToJson(f.Ad);
  j["Bd"] = VectorJson(f.Bd.col(0));
  j["C"] = ToJson(f.C);
  j["W"] = ToJson(f.W);
  j["V"] = ToJson(f.V);
  j["L"] = ToJson(f.L);
  j["P"] = ToJson(f.P);
  j["P_posterior"] = ToJson(f.P_posterior);
  j["dare_residual"] = f.relative_residual;
  j["estimator_poles"] = PolesJson(f.estimator_poles);
  j["K"] = VectorJson(o.K.transpose());
  j["closed_loop_poles"] = PolesJson(o.lqg.closed_loop_poles);
  j["margins"] = MarginsJson(o.lqg.margins);
  j["state_feedback_margins"] = MarginsJson(o.lqg.state_feedback_margins);
  // how much of the state-feedback loop's margin the LQG loop keeps
  j["margin_kept"] = {
      {"gain_upper", Ratio(o.lqg.margins.gain_upper, o.lqg.state_feedback_margins.gain_upper)},
      {"phase", Ratio(o.lqg.margins.phase_deg, o.lqg.state_feedback_margins.phase_deg)}};
  j["assumptions"] = o.assumptions;
  return j;
}

std::string KalmanText(const KalmanOutcome& o) {
  const KalmanDesign& f = o.filter;
  std::string s = fmt::format(
      "steady-state Kalman filter of the sampled upright rig, Ts = {} s (C: x, th1, th2)\n",
      f.period_s);
  s += "  L (x_k|k = x_k|k-1 + L (y_k - C x_k|k-1)):\n" + MatrixText(f.L, "    ");
  s += "  estimator poles |z|:";
  for (const double m : Moduli(f.estimator_poles)) s += fmt::format(" {:.6f}", m);
  s += "\n  LQG loop (u_k = -K x_k|k) poles |z|:";
  for (const double m : Moduli(o.lqg.closed_loop_poles)) s += fmt::format(" {:.6f}", m);
  const auto margin = [](const Margins& m) {
    return fmt::format("{}; gain up {}, phase {}", m.closed_loop_stable ? "stable" : "UNSTABLE",
                       m.gain_upper ? fmt::format("x{:.3f}", *m.gain_upper) : "unbounded",
                       m.phase_deg ? fmt::format("{:.1f} deg", *m.phase_deg) : "none");
  };
  s += "\n  margins at the plant input: LQG " + margin(o.lqg.margins) + "\n";
  s +=
      "                              state feedback " + margin(o.lqg.state_feedback_margins) + "\n";
  s += "  assumptions:\n";
  for (const std::string& a : o.assumptions) s += "    - " + a + "\n";
  return s;
}

}  // namespace cpdip::docs
