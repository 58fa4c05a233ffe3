#include "cpdip/swingup/plan.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>

#include "cpdip/core/error.hpp"
#include "cpdip/swingup/dynamics.hpp"
#include "ipopt_solve.hpp"

// The planner: the request checked, the sequence of solves (a fixed T; or
// for the shortest T a plan at the longest T, T free, then the shortest on
// the loop's 1 ms grid), the samples; and the least limits a plan needs.
// The solver's adapter is ipopt_adapter.cpp, the sampling sample.cpp.

namespace cpdip::swingup {
namespace {

using detail::RunIpopt;

void Check(const PlanRequest& r) {
  auto bad = [](std::string_view what, double v, std::string_view expected) {
    throw InputError(fmt::format("swing-up plan: {} = {} ({})", what, v, expected));
  };
  const PlanLimits& L = r.limits;
  if (!(r.intervals >= 10 && r.intervals <= 5000))
    bad("intervals", r.intervals, "expected 10 .. 5000");
  // a swing-up is seconds long; the bound keeps the 1 ms samples (and their
  // gains) within memory
  constexpr double kLongest = 600.0;
  if (!r.min_time && !(r.duration_s > 0.0 && r.duration_s <= kLongest))
    bad("duration", r.duration_s, "expected a duration > 0 s and at most 600 s");
  if (r.min_time && !(r.min_duration_s > 0.0 && r.min_duration_s < r.max_duration_s &&
                      r.max_duration_s <= kLongest))
    bad("the shortest duration searched", r.min_duration_s,
        "expected 0 < shortest < longest <= 600 s");
  if (!(std::isfinite(L.max_voltage_v) && L.max_voltage_v > 0.0))
    bad("max voltage", L.max_voltage_v, "expected a finite voltage > 0 V");
  if (!(L.force_limit_n > 0.0)) bad("force limit", L.force_limit_n, "expected > 0 N");
  if (!(std::isfinite(L.rail_half_travel_m) && L.rail_half_travel_m > 0.0))
    bad("rail half travel", L.rail_half_travel_m, "expected a finite travel > 0 m");
  if (!(L.rail_margin_m >= 0.0 && L.rail_margin_m < L.rail_half_travel_m))
    bad("rail margin", L.rail_margin_m, "expected 0 <= margin < the rail's half travel");
  if (!(L.max_link_rate_rad_s > 0.0)) bad("link rate limit", L.max_link_rate_rad_s, "expected > 0");
  if (!(L.max_cart_speed_m_s > 0.0)) bad("cart speed limit", L.max_cart_speed_m_s, "expected > 0");
  if (!(std::isfinite(r.tolerance) && r.tolerance > 0.0 && r.tolerance < 1e-2))
    bad("tolerance", r.tolerance, "expected 0 < tolerance < 1e-2");
  if (r.start && !r.start->allFinite()) {
    throw InputError("swing-up plan: the start state must be finite");
  }
  if (r.min_time && (r.start || r.warm_offset_s != 0.0)) {
    throw InputError(
        "swing-up plan: a replan (a start or a warm offset) has its duration given: expected "
        "min_time false");
  }
  if (!std::isfinite(r.warm_offset_s) || r.warm_offset_s < 0.0)
    bad("warm offset", r.warm_offset_s, "expected a finite offset >= 0 s");
}

}  // namespace

PlanLimits LimitsOf(const Rig& rig) {
  PlanLimits L;
  L.max_voltage_v = rig.actuator.max_voltage_v;
  L.force_limit_n = rig.actuator.force_limit_n;
  L.rail_half_travel_m = rig.rail.half_travel_m;
  return L;
}

Plan PlanSwingUp(const Rig& rig, const PlanRequest& request, const Plan* warm) {
  Check(request);
  const EulerLagrangeModel model(rig);
  const DriveModel dm = DriveModel::Of(model);
  Plan plan;
  plan.limits = request.limits;
  const auto start = std::chrono::steady_clock::now();
  const bool replan = request.start.has_value() || request.warm_offset_s != 0.0;
  if (warm != nullptr && request.warm_offset_s != 0.0 &&
      !(request.warm_offset_s > 0.0 && request.warm_offset_s < warm->duration_s)) {
    throw InputError(
        fmt::format("swing-up plan: warm offset {} s: expected within the warm plan's 0 .. {} s",
                    request.warm_offset_s, warm->duration_s));
  }
  const Collocation* warm_c = warm != nullptr && warm->collocation.intervals() > 0 &&
                                      (replan || warm->collocation.intervals() == request.intervals)
                                  ? &warm->collocation
                                  : nullptr;
  detail::Solve s;
  if (!request.min_time) {
    // the duration on the loop's 1 ms grid
    const double T = std::max(1.0, std::round(request.duration_s / plan.period_s)) * plan.period_s;
    s = RunIpopt(dm, request, T, false, warm_c);
    plan.solver.iterations = s.iterations;
  } else {
    // a plan at the longest duration searched (or the warm one), then T free,
    // then again at the shortest T rounded up to the loop's 1 ms
    detail::Solve first = warm_c != nullptr
                              ? detail::Solve{true, "Solve_Succeeded", *warm_c, 0}
                              : RunIpopt(dm, request, request.max_duration_s, false, nullptr);
    plan.solver.iterations += first.iterations;
    s = first;
    if (first.converged) {
      detail::Solve fast =
          RunIpopt(dm, request, first.collocation.duration_s, true, &first.collocation);
      plan.solver.iterations += fast.iterations;
      if (fast.converged) {
        const double T =
            std::ceil(fast.collocation.duration_s / plan.period_s - 1e-9) * plan.period_s;
        detail::Solve fixed = RunIpopt(dm, request, T, false, &fast.collocation);
        plan.solver.iterations += fixed.iterations;
        s = fixed.converged ? fixed : fast;
      } else {
        s = fast;
      }
    }
  }
  plan.solver.time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  plan.solver.status = s.status;
  plan.collocation = s.collocation;
  if (plan.collocation.intervals() == 0) return plan;
  plan.duration_s = plan.collocation.duration_s;
  detail::SamplePlan(rig, plan, request.limits.max_voltage_v);
  // within every limit, to the solver's tolerance (scaled: a bound of 10 V
  // met to 1e-9 relative)
  const PlanLimits& L = request.limits;
  const double slack = 1e-6;
  plan.feasible = s.converged && plan.max_abs_u_v <= L.max_voltage_v * (1 + slack) &&
                  plan.max_abs_x_m <= L.MaxCartTravel() * (1 + slack) + slack &&
                  plan.max_abs_force_n <= L.force_limit_n * (1 + slack) && plan.defect_max < 1e-6;
  return plan;
}

NeededLimits FindNeededLimits(const Rig& rig, const PlanRequest& request) {
  NeededLimits needed;
  auto feasible = [&](double voltage, double rail) {
    PlanRequest r = request;
    r.limits.max_voltage_v = voltage;
    r.limits.rail_half_travel_m = rail;
    return PlanSwingUp(rig, r, nullptr).feasible;
  };
  // bisection on a log scale between the rig's value (infeasible) and 10x,
  // to 2% (7 solves after the bracket)
  auto least = [&](double from, auto&& ok) -> std::optional<double> {
    double lo = from, hi = 10.0 * from;
    if (!ok(hi)) return std::nullopt;
    while (hi / lo > 1.02) {
      const double mid = std::sqrt(lo * hi);
      (ok(mid) ? hi : lo) = mid;
    }
    return hi;
  };
  const double v0 = request.limits.max_voltage_v, rail0 = request.limits.rail_half_travel_m;
  needed.max_voltage_searched_v = 10.0 * v0;
  needed.rail_searched_m = 10.0 * rail0;
  // each with the other limit as the request has it
  needed.max_voltage_v = least(v0, [&](double v) { return feasible(v, rail0); });
  needed.rail_half_travel_m = least(rail0, [&](double rail) { return feasible(v0, rail); });
  return needed;
}

std::string NeededLimitsText(const NeededLimits& needed, const PlanLimits& limits) {
  std::string t =
      "  what would make one (found by the planner, to 2%), each with the other limit as it is:\n";
  t += needed.max_voltage_v
           ? fmt::format("    actuator.max_voltage >= {:.3g} V (with the rig's rail, {:g} m)\n",
                         *needed.max_voltage_v, limits.rail_half_travel_m)
           : fmt::format(
                 "    no actuator.max_voltage up to {:g} V does (with the rig's rail, {:g} "
                 "m)\n",
                 needed.max_voltage_searched_v, limits.rail_half_travel_m);
  t += needed.rail_half_travel_m
           ? fmt::format("    rail.half_travel >= {:.3g} m (with the rig's {:g} V)\n",
                         *needed.rail_half_travel_m, limits.max_voltage_v)
           : fmt::format("    no rail.half_travel up to {:g} m does (with the rig's {:g} V)\n",
                         needed.rail_searched_m, limits.max_voltage_v);
  return t;
}

}  // namespace cpdip::swingup
