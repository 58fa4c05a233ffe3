#pragma once
/// @file
/// The swing-up plan: a trajectory from the hanging rest to the upright rest
/// within the rig's limits, by direct collocation (Hermite-Simpson, separated
/// form) solved with IPOPT (docs/swingup.md).
///
/// The decision variables are the state and the command at N + 1 knots and
/// at the N intervals' midpoints; the constraints per interval are
/// Hermite-Simpson's two defects,
/// \f[ x_c = \tfrac12(x_k + x_{k+1}) + \tfrac h8 (f_k - f_{k+1}), \qquad
///     x_{k+1} = x_k + \tfrac h6 (f_k + 4 f_c + f_{k+1}), \f]
/// with \f$f = f(x, u)\f$ of swingup/dynamics.hpp and h = T / N; their
/// Jacobian is exact (forward-mode AutoDiff) and sparse. The objective is
/// the command's energy \f$\int u^2 dt\f$ by Simpson's rule, or, for the
/// shortest plan, T plus a small multiple of it.

#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "cpdip/core/types.hpp"
#include "cpdip/model/rig.hpp"

namespace cpdip::swingup {

/// What the plan must stay within. From the rig: LimitsOf(rig).
struct PlanLimits {
  double max_voltage_v = 10.0;  ///< |u| <= this (the rig's actuator.max_voltage)
  double force_limit_n = 1e6;   ///< |F(u, xd)| <= this (the drive's force limit)
  /// the rail's half travel, m: the cart's centre may go this far either
  /// way from the middle (the rig's rail.half_travel)
  double rail_half_travel_m = 0.5;
  double rail_margin_m = 0.1;  ///< the plan keeps |x| <= half travel - margin
  /// |th1d|, |th2d| <= this, rad/s; +inf: none
  double max_link_rate_rad_s = std::numeric_limits<double>::infinity();
  /// |xd| <= this, m/s; +inf: none
  double max_cart_speed_m_s = std::numeric_limits<double>::infinity();
  /// the plan's largest |x|
  double MaxCartTravel() const { return rail_half_travel_m - rail_margin_m; }
};

/// The link-rate limit of a plan meant to be tracked (`cpdip swingup plan`'s
/// and a scenario's default), rad/s: without one the plan whips link 2
/// through about 50 rad/s, which eq 32's 10 Hz filters lag by a large angle
/// and a 1 ms loop resolves poorly (docs/swingup.md).
inline constexpr double kTrackableLinkRate = 10.0;

/// The rig's own limits: its max_voltage, force limit and rail.half_travel.
PlanLimits LimitsOf(const Rig& rig);

struct PlanRequest {
  double duration_s = 3.0;  ///< T, s, at most 600 (ignored with min_time)
  bool min_time = false;    ///< the shortest T for which a plan exists
  /// with min_time: T's range searched, s
  double min_duration_s = 0.5, max_duration_s = 10.0;
  int intervals = 150;      ///< N, collocation intervals (>= 10)
  PlanLimits limits;        ///< LimitsOf(rig) unless changed
  double tolerance = 1e-9;  ///< IPOPT's tol and constr_viol_tol
  int max_iterations = 3000;
  /// where th1 ends: 0 (upright through the shorter way in the guess) or
  /// 2 pi; both are the upright rest
  double final_th1_rad = 0.0;
  /// where the plan starts: absent, the hanging rest [0, pi, 0, 0, 0, 0] with
  /// 0 V; given (a replan from an estimate), that state with the first
  /// command free within the limits
  std::optional<State> start;
  /// with a warm plan: the new plan's t = 0 is the warm plan's t =
  /// warm_offset_s (a replan from part of the way along it), and the guess
  /// is the warm plan from there on, stretched over the new duration and
  /// its intervals (IPOPT's multipliers are kept only for the same problem:
  /// no start, no offset, the same intervals)
  double warm_offset_s = 0.0;
};

/// The collocation solution: the knots and midpoints as IPOPT returned them.
struct Collocation {
  double duration_s = 0.0;
  std::vector<State> x;         ///< N + 1 knots
  std::vector<double> u;        ///< N + 1
  std::vector<State> x_mid;     ///< N midpoints
  std::vector<double> u_mid;    ///< N
  std::vector<double> z;        ///< IPOPT's primal solution (for a warm start)
  std::vector<double> z_lower;  ///< its bound multipliers
  std::vector<double> z_upper;
  std::vector<double> lambda;  ///< its constraint multipliers
  bool free_time = false;      ///< solved for the shortest T (a warm start's problem)
  int intervals() const { return static_cast<int>(u_mid.size()); }
};

struct SolverInfo {
  std::string status;   ///< IPOPT's return status ("Solve_Succeeded", ...)
  int iterations = 0;   ///< over every solve (min_time: all of them)
  double time_s = 0.0;  ///< wall time of the solves
};

struct Plan {
  bool feasible = false;  ///< IPOPT converged to a point within every limit
  double duration_s = 0.0;
  /// the 1 ms samples (period_s apart), t = 0 .. T: the command held over
  /// [t_k, t_k + Ts), the quadratic's value at the middle of that sample,
  /// within the voltage limit; the state, the model's motion under the held
  /// commands from the interval's knot (RK4 at 0.125 ms), started again from
  /// the collocation's state at each knot (docs/swingup.md, "The samples")
  double period_s = 1e-3;
  std::vector<double> t;
  std::vector<State> x;
  std::vector<double> u;
  double max_abs_u_v = 0.0;  ///< over the collocation's knots and midpoints
  double max_abs_x_m = 0.0;
  double max_abs_force_n = 0.0;
  double defect_max = 0.0;  ///< the largest collocation defect (either kind)
  double energy_v2s = 0.0;  ///< int u^2 dt, V^2 s
  SolverInfo solver;
  PlanLimits limits;
  Collocation collocation;
};

/// Plans a swing-up from the hanging rest [0, pi, 0, 0, 0, 0] (or the
/// request's start) to the upright rest [0, final_th1, 0, 0, 0, 0] for `rig`
/// (its model and drive). With `warm` (a previous plan with the same number
/// of intervals), IPOPT starts from its solution and multipliers; with a
/// start or a warm offset, from the warm plan's motion from the offset on.
/// Throws InputError on a bad request; an infeasible one returns feasible =
/// false with IPOPT's status.
Plan PlanSwingUp(const Rig& rig, const PlanRequest& request, const Plan* warm = nullptr);

/// The state and command of the collocation at time t (0 <= t <= T): the
/// cubic Hermite interpolation of the state through the knots with their
/// derivatives, and the quadratic through the knots' and midpoint's commands.
struct PlanPoint {
  State x;
  double u;
};
PlanPoint Interpolate(const Rig& rig, const Collocation& c, double t);

/// The collocation's defects at a solution: the largest absolute value of
/// either kind, over every interval (what IPOPT drove to zero).
double MaxDefect(const Rig& rig, const Collocation& c);

/// When no plan exists within the limits: the least max_voltage (with the
/// request's rail) and the least rail half travel (with the request's
/// voltage) for which the planner finds one, each by bisection on a log
/// scale to 2% between the request's value and 10 times it, with plans of
/// the same duration (or min_time). Each figure holds with the other limit
/// as the request has it; one that no value up to 10x serves is empty.
struct NeededLimits {
  std::optional<double> max_voltage_v;       ///< with the request's rail; empty: none up to 10x
  std::optional<double> rail_half_travel_m;  ///< with the request's voltage; empty: none up to 10x
  double max_voltage_searched_v = 0.0;       ///< the search's upper end, 10x the request's
  double rail_searched_m = 0.0;              ///< the search's upper end, 10x the request's
};
NeededLimits FindNeededLimits(const Rig& rig, const PlanRequest& request);

/// `needed` as `cpdip swingup plan` says it (its lines after "no plan
/// within these limits"), each figure with the other limit as `limits`
/// (the request's) has it.
std::string NeededLimitsText(const NeededLimits& needed, const PlanLimits& limits);

}  // namespace cpdip::swingup
