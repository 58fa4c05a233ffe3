#include "cpdip/swingup/problem.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "cpdip/core/error.hpp"

namespace cpdip::swingup {

namespace {

// a warm start from part of the way along another plan (or from another
// start): its motion, not its multipliers
bool Shifted(const PlanRequest& r, const Collocation& warm) {
  return r.start.has_value() || r.warm_offset_s != 0.0 || warm.intervals() != r.intervals;
}

void Bounds(const PlanRequest& r, CollocationProblem& p) {
  const PlanLimits& L = r.limits;
  const int n = p.intervals;
  auto point = [&](int at) {
    double* lo = p.z_lower.data() + at;
    double* hi = p.z_upper.data() + at;
    lo[0] = -L.MaxCartTravel(), hi[0] = L.MaxCartTravel();
    lo[1] = -kUnbounded, hi[1] = kUnbounded;
    lo[2] = -kUnbounded, hi[2] = kUnbounded;
    const double v = std::isfinite(L.max_cart_speed_m_s) ? L.max_cart_speed_m_s : kUnbounded;
    lo[3] = -v, hi[3] = v;
    const double w = std::isfinite(L.max_link_rate_rad_s) ? L.max_link_rate_rad_s : kUnbounded;
    lo[4] = -w, hi[4] = w;
    lo[5] = -w, hi[5] = w;
    lo[kControl] = -p.u_max_v, hi[kControl] = p.u_max_v;
  };
  for (int k = 0; k < n; ++k) point(HermiteSimpson::Knot(k)), point(HermiteSimpson::Mid(k));
  point(HermiteSimpson::Knot(n));
  // the hanging rest with 0 V (or the request's start, its command free),
  // the upright rest with 0 V
  const State from = r.start.value_or(State{0.0, std::numbers::pi, 0.0, 0.0, 0.0, 0.0});
  const State to = State{0.0, r.final_th1_rad, 0.0, 0.0, 0.0, 0.0};
  const int first = HermiteSimpson::Knot(0), last = HermiteSimpson::Knot(n);
  for (int i = 0; i < kStates; ++i) {
    p.z_lower[first + i] = p.z_upper[first + i] = from[i];
    p.z_lower[last + i] = p.z_upper[last + i] = to[i];
  }
  if (!r.start) p.z_lower[first + kControl] = p.z_upper[first + kControl] = 0.0;
  p.z_lower[last + kControl] = p.z_upper[last + kControl] = 0.0;
  // T within the range searched, or fixed by equal bounds
  p.z_lower[p.time_index] = p.free_time ? r.min_duration_s : p.duration_s;
  p.z_upper[p.time_index] = p.free_time ? r.max_duration_s : p.duration_s;
  const int defects = kIntervalDefects * n;
  for (int j = 0; j < p.NumRows(); ++j) {
    const bool force = j >= defects;
    p.g_lower[j] = force ? -L.force_limit_n : 0.0;
    p.g_upper[j] = force ? L.force_limit_n : 0.0;
  }
}

void Guess(const DriveModel& dm, const PlanRequest& r, const Collocation* warm,
           CollocationProblem& p) {
  const int n = p.intervals;
  double* z = p.guess.data();
  const int time = p.time_index;
  if (warm != nullptr && Shifted(r, *warm)) {
    // a replan: the warm plan from its offset on, stretched over this
    // plan's duration, the first knot the start itself
    const double T = p.duration_s, span = warm->duration_s - r.warm_offset_s;
    auto along = [&](double s, double* q) {
      const PlanPoint w = InterpolateCollocation(
          dm, *warm, std::clamp(r.warm_offset_s + s * span, 0.0, warm->duration_s));
      for (int i = 0; i < kStates; ++i) q[i] = w.x[i];
      q[kControl] = std::clamp(w.u, -p.u_max_v, p.u_max_v);
    };
    for (int k = 0; k <= n; ++k) {
      along(static_cast<double>(k) / n, z + HermiteSimpson::Knot(k));
      if (k < n) along((k + 0.5) / n, z + HermiteSimpson::Mid(k));
    }
    if (r.start) {
      for (int i = 0; i < kStates; ++i) z[HermiteSimpson::Knot(0) + i] = (*r.start)[i];
    }
    z[time] = T;
    return;
  }
  // (a fixed T's guess is its bound; a free one starts from the warm plan's)
  if (warm != nullptr && static_cast<int>(warm->z.size()) == p.NumVars() &&
      warm->free_time == p.free_time) {
    std::copy(warm->z.begin(), warm->z.end(), z);
    p.same_as_warm = true;
    z[time] = p.free_time ? warm->duration_s : p.duration_s;
    return;
  }
  if (warm != nullptr && warm->intervals() == n) {
    // a plan of the same N but another problem (T free where it was fixed,
    // or fixed where it was free)
    for (int k = 0; k <= n; ++k) {
      for (int i = 0; i < kStates; ++i) z[HermiteSimpson::Knot(k) + i] = warm->x[k][i];
      z[HermiteSimpson::Knot(k) + kControl] = warm->u[k];
      if (k == n) break;
      for (int i = 0; i < kStates; ++i) z[HermiteSimpson::Mid(k) + i] = warm->x_mid[k][i];
      z[HermiteSimpson::Mid(k) + kControl] = warm->u_mid[k];
    }
    z[time] = p.free_time ? warm->duration_s : p.duration_s;
    return;
  }
  // cold: th1 from pi to its end by a smooth step, the rest at 0
  const double T = p.duration_s;
  auto guess = [&](double s, double* q) {
    const double step = s * s * (3.0 - 2.0 * s), rate = 6.0 * s * (1.0 - s) / T;
    const double span = r.final_th1_rad - std::numbers::pi;
    q[0] = 0.0, q[1] = std::numbers::pi + span * step, q[2] = 0.0;
    q[3] = 0.0, q[4] = span * rate, q[5] = 0.0, q[kControl] = 0.0;
  };
  for (int k = 0; k <= n; ++k) {
    guess(static_cast<double>(k) / n, z + HermiteSimpson::Knot(k));
    if (k < n) guess((k + 0.5) / n, z + HermiteSimpson::Mid(k));
  }
  z[time] = T;
}

}  // namespace

CollocationProblem MakeCollocationProblem(const DriveModel& dm, const PlanRequest& r,
                                          double duration_s, bool free_time,
                                          const Collocation* warm) {
  CollocationProblem p;
  p.intervals = r.intervals;
  p.free_time = free_time;
  p.duration_s = duration_s;
  const double alpha = std::abs(dm.alpha);
  p.u_max_v = r.limits.max_voltage_v;
  // force mode: |F| = alpha |u|, a bound on u; speed mode: a linear row
  p.force_rows = dm.beta != 0.0 && r.limits.force_limit_n < 1e6;
  if (dm.beta == 0.0 && alpha > 0.0)
    p.u_max_v = std::min(p.u_max_v, r.limits.force_limit_n / alpha);
  if (free_time) {
    p.time_weight = 1.0;
    p.energy_weight = 0.01 / (p.u_max_v * p.u_max_v);
  }
  const HermiteSimpson hs(dm, r.intervals);
  p.time_index = hs.TimeIndex();
  p.z_lower.assign(static_cast<std::size_t>(hs.NumVars()), 0.0);
  p.z_upper.assign(p.z_lower.size(), 0.0);
  p.guess.assign(p.z_lower.size(), 0.0);
  const int rows = hs.NumDefects() + (p.force_rows ? 2 * r.intervals + 1 : 0);
  p.g_lower.assign(static_cast<std::size_t>(rows), 0.0);
  p.g_upper.assign(p.g_lower.size(), 0.0);
  Bounds(r, p);
  Guess(dm, r, warm, p);
  return p;
}

PlanPoint InterpolateCollocation(const DriveModel& dm, const Collocation& c, double t) {
  const int n = c.intervals();
  if (n < 1 || !(t >= 0.0 && t <= c.duration_s))
    throw InputError(
        fmt::format("swing-up plan: time {} s outside the plan's 0 .. {} s", t, c.duration_s));
  const double h = c.duration_s / n;
  const int k = std::min(static_cast<int>(t / h), n - 1);
  const double s = (t - k * h) / h;
  const State fk = dm.Derivative<double>(c.x[k], c.u[k]);
  const State fk1 = dm.Derivative<double>(c.x[k + 1], c.u[k + 1]);
  // cubic Hermite on [0, 1] with end slopes h f
  const double s2 = s * s, s3 = s2 * s;
  const double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s, h01 = -2 * s3 + 3 * s2,
               h11 = s3 - s2;
  PlanPoint p;
  p.x = h00 * c.x[k] + h10 * h * fk + h01 * c.x[k + 1] + h11 * h * fk1;
  // the quadratic through (0, u_k), (1/2, u_c), (1, u_k+1)
  p.u =
      c.u[k] * (2 * s - 1) * (s - 1) + c.u_mid[k] * 4 * s * (1 - s) + c.u[k + 1] * s * (2 * s - 1);
  return p;
}

}  // namespace cpdip::swingup
