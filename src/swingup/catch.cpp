#include "cpdip/swingup/catch.hpp"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <vector>

#include "cpdip/control/kalman.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/numerics/riccati.hpp"

namespace cpdip::swingup {

namespace {

// the 64 sign patterns of a box's vertices, s_i = +-1
State Vertex(const State& half_widths, int pattern) {
  State v;
  for (int i = 0; i < 6; ++i) v[i] = ((pattern >> i) & 1) != 0 ? half_widths[i] : -half_widths[i];
  return v;
}

constexpr int kMaxGrowths = 16;  // 1.25^16: 35 times the linear box
constexpr int kMaxShrinks = 8;   // 0.7^8: a 17th of it

}  // namespace

Criterion CatchCriterion() {
  Criterion c;
  c.horizon_s = 3.0;
  return c;
}

CatchRegion FindCatchRegion(const SimulationConfig& swing, const Criterion& criterion,
                            int threads) {
  // the stationary loop alone
  SimulationConfig base = swing;
  base.controller.tracking = nullptr;
  base.controller.catch_region = State::Zero();
  base.replanning.reset();
  base.supervisor.tracking_error.reset();
  const ControllerParams p = EffectiveControllerParams(base);
  const Rig& model = base.controller.model_rig ? *base.controller.model_rig : base.rig;

  // 1. the linear box
  const SampledModel m = SampledUprightModel(model, p.period_s);
  const Eigen::MatrixXd K = p.K;  // 1 x 6
  const Eigen::MatrixXd A = m.Ad - m.Bd * K;
  const double radius = A.eigenvalues().cwiseAbs().maxCoeff();
  if (!(radius < 1.0)) {
    throw InputError(fmt::format(
        "early catch: the stationary gain leaves the sampled upright model unstable (spectral "
        "radius {:.4f}): no region to catch in",
        radius));
  }
  const Eigen::MatrixXd P = SolveStein(A, Eigen::MatrixXd::Identity(6, 6));
  const double rho = p.max_voltage_v * p.max_voltage_v / (K * P.ldlt().solve(K.transpose()))(0, 0);
  State shape;
  for (int i = 0; i < 6; ++i) shape[i] = 1.0 / std::sqrt(P(i, i));
  double worst = 0.0;
  for (int s = 0; s < 64; ++s) {
    const State v = Vertex(shape, s);
    worst = std::max(worst, v.dot(P * v));
  }
  const State linear = shape * std::sqrt(rho / worst);

  // 2. sized on the rig: the largest multiple (by 1.25) whose every vertex
  // the stationary loop catches, or the largest fraction (by 0.7)
  LocalExecutor executor(criterion, threads);
  CatchRegion r;
  const auto all_caught = [&](double scale) {
    std::vector<SimulationConfig> runs;
    for (int s = 0; s < 64; ++s) {
      SimulationConfig c = JudgedConfig(base, criterion);
      c.x0 = base.controller.x_ref + Vertex(linear * scale, s);
      runs.push_back(std::move(c));
    }
    const std::vector<Verdict> verdicts = executor.Run(runs);
    r.runs += static_cast<int>(verdicts.size());
    return std::all_of(verdicts.begin(), verdicts.end(),
                       [](const Verdict& v) { return v.ran && v.caught; });
  };
  double scale = 1.0;
  if (all_caught(scale)) {
    for (int grown = 0; grown < kMaxGrowths && all_caught(scale * 1.25); ++grown) scale *= 1.25;
  } else {
    int shrunk = 0;
    for (; shrunk < kMaxShrinks && !all_caught(scale * 0.7); ++shrunk) scale *= 0.7;
    if (shrunk == kMaxShrinks) return r;  // none: the catch at the plan's end
    scale *= 0.7;
  }
  r.half_widths = linear * scale;
  r.scale = scale;
  return r;
}

}  // namespace cpdip::swingup
