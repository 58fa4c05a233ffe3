#include <algorithm>
#include <cmath>

#include "cpdip/numerics/rk4.hpp"
#include "cpdip/swingup/collocation.hpp"
#include "cpdip/swingup/dynamics.hpp"
#include "cpdip/swingup/plan.hpp"
#include "cpdip/swingup/problem.hpp"
#include "ipopt_solve.hpp"

// A plan's samples at the loop's period, its figures, and the collocation
// between its points.

namespace cpdip::swingup {

namespace detail {

void SamplePlan(const Rig& rig, Plan& plan, double max_voltage_v) {
  const Collocation& c = plan.collocation;
  const DriveModel dm = DriveModel::Of(EulerLagrangeModel(rig));
  const double Ts = plan.period_s;
  const int samples = static_cast<int>(std::lround(c.duration_s / Ts));
  plan.t.resize(samples + 1);
  plan.x.resize(samples + 1);
  plan.u.resize(samples + 1);
  // the command held over each sample: the collocation's quadratic at the
  // sample's middle, within the voltage limit (the bound holds at the knots
  // and midpoints only: where the command switches between the limits the
  // quadratic overshoots between them, by 0.9 V in the built-in rig's plan);
  // the last sample (the upright rest) holds 0 V
  for (int j = 0; j <= samples; ++j) {
    plan.t[j] = j * Ts;
    plan.u[j] =
        j == samples
            ? 0.0
            : std::clamp(InterpolateCollocation(dm, c, std::min((j + 0.5) * Ts, c.duration_s)).u,
                         -max_voltage_v, max_voltage_v);
  }
  // the states: within each interval the model itself, integrated from the
  // interval's knot under the held commands (classical RK4, 0.125 ms steps:
  // a local error near 1e-14 at the plan's rates), so that every sample is
  // on a true motion of the model; each knot starts afresh from the
  // collocation's state, which the defects keep within the method's local
  // error of where the previous interval's motion ended
  const int n = c.intervals();
  const double h = c.duration_s / n;
  auto advance = [&](State y, double u, double span) {
    const int steps = std::max(1, static_cast<int>(std::ceil(span / 1.25e-4 - 1e-9)));
    const auto f = [&](const State& s) { return State(dm.Derivative<double>(s, u)); };
    for (int i = 0; i < steps; ++i) y = Rk4Step(f, y, span / steps);
    return y;
  };
  int j = 0;
  for (int k = 0; k < n; ++k) {
    const double t_end = k + 1 == n ? c.duration_s : (k + 1) * h;
    double t = k * h;
    State y = c.x[k];
    for (; j < samples && plan.t[j] < t_end - 1e-12; ++j) {
      // from t to the sample's time: under the command of the sample before
      if (plan.t[j] > t + 1e-12) {
        y = advance(y, plan.u[std::max(j - 1, 0)], plan.t[j] - t);
        t = plan.t[j];
      }
      plan.x[j] = y;
    }
  }
  plan.x[samples] = c.x.back();  // the upright rest
  plan.max_abs_u_v = plan.max_abs_x_m = plan.max_abs_force_n = 0.0;
  auto visit = [&](const State& x, double u) {
    plan.max_abs_u_v = std::max(plan.max_abs_u_v, std::abs(u));
    plan.max_abs_x_m = std::max(plan.max_abs_x_m, std::abs(x[0]));
    plan.max_abs_force_n = std::max(plan.max_abs_force_n, std::abs(dm.Force(u, x[3])));
  };
  for (int k = 0; k < c.intervals(); ++k) visit(c.x[k], c.u[k]), visit(c.x_mid[k], c.u_mid[k]);
  visit(c.x.back(), c.u.back());
  double energy = 0.0;
  for (int k = 0; k < c.intervals(); ++k)
    energy += c.u[k] * c.u[k] + 4.0 * c.u_mid[k] * c.u_mid[k] + c.u[k + 1] * c.u[k + 1];
  plan.energy_v2s = energy * c.duration_s / (6.0 * c.intervals());
  plan.defect_max = MaxDefect(rig, c);
}

}  // namespace detail

PlanPoint Interpolate(const Rig& rig, const Collocation& c, double t) {
  return InterpolateCollocation(DriveModel::Of(EulerLagrangeModel(rig)), c, t);
}

double MaxDefect(const Rig& rig, const Collocation& c) {
  const int n = c.intervals();
  const HermiteSimpson hs(DriveModel::Of(EulerLagrangeModel(rig)), n);
  std::vector<double> z(hs.NumVars()), g(hs.NumDefects());
  z[hs.TimeIndex()] = c.duration_s;
  for (int k = 0; k <= n; ++k) {
    std::copy(c.x[k].begin(), c.x[k].end(), z.begin() + HermiteSimpson::Knot(k));
    z[HermiteSimpson::Knot(k) + kControl] = c.u[k];
    if (k == n) break;
    std::copy(c.x_mid[k].begin(), c.x_mid[k].end(), z.begin() + HermiteSimpson::Mid(k));
    z[HermiteSimpson::Mid(k) + kControl] = c.u_mid[k];
  }
  hs.Defects(z.data(), g.data());
  double worst = 0.0;
  for (const double d : g) worst = std::max(worst, std::abs(d));
  return worst;
}

}  // namespace cpdip::swingup
