#pragma once
/// @file
/// The swing-up's collocation problem, apart from any solver: the bounds on
/// every variable (the limits, the start and the end, the range of T), the
/// bounds on every constraint row, the objective's weights and the first
/// guess. swingup/ipopt_adapter.cpp hands it to IPOPT; a test builds it and
/// checks it without one.
///
/// The variables are HermiteSimpson's (collocation.hpp: per point the six
/// states then the command, kPointVars; then T, fixed by equal bounds or
/// free within the range searched: one layout). The rows are the
/// 12 N defects (kIntervalDefects per interval), each bounded to 0, then in
/// speed mode with a force limit the drive's force at every knot and
/// midpoint (2 N + 1 rows, within +-force_limit_n).

#include <vector>

#include "cpdip/swingup/collocation.hpp"
#include "cpdip/swingup/plan.hpp"

namespace cpdip::swingup {

/// What the solver is given (infinity: kUnbounded).
struct CollocationProblem {
  int intervals = 0;
  /// T free within [min_duration_s, max_duration_s]; else fixed, by its
  /// equal bounds (the layout, the derivatives and the guess's T are alike)
  bool free_time = false;
  int time_index = -1;      ///< HermiteSimpson::TimeIndex(): T's bounds and guess
  double duration_s = 0.0;  ///< T when fixed; the guess's T when free
  /// the objective, time_weight T + energy_weight E: E alone for a fixed T;
  /// for the shortest T, T with E a tie-break (at most 1% of T at full
  /// voltage throughout: energy_weight = 0.01 / u_max^2)
  double time_weight = 0.0, energy_weight = 1.0;
  double u_max_v = 0.0;     ///< the command's bound (force mode: the force limit over alpha)
  bool force_rows = false;  ///< speed mode with a force limit: the force rows follow the defects
  std::vector<double> z_lower, z_upper;  ///< per variable
  std::vector<double> g_lower, g_upper;  ///< per row
  std::vector<double> guess;             ///< the first point, per variable
  /// the guess came from a warm plan of the same problem: its multipliers
  /// may start the solver too
  bool same_as_warm = false;
  int NumVars() const { return static_cast<int>(z_lower.size()); }
  int NumRows() const { return static_cast<int>(g_lower.size()); }
};

/// IPOPT's infinity (its nlp_*_bound_inf is 1e19: beyond it, no bound).
inline constexpr double kUnbounded = 1e20;

/// The problem of `request` on `drive` with T = duration_s (the guess's T
/// when free_time, T free within the request's min_duration_s ..
/// max_duration_s), its guess from `warm` when given: part of the way along
/// it or from another start (its motion stretched over this plan), its
/// solution as it stands for the same problem, or its knots and midpoints
/// for the same N; a smooth step of th1 from pi to its end otherwise.
CollocationProblem MakeCollocationProblem(const DriveModel& drive, const PlanRequest& request,
                                          double duration_s, bool free_time,
                                          const Collocation* warm);

/// The collocation's state and command at t in [0, T]: the cubic Hermite
/// through the knots' states and derivatives, the quadratic through the
/// commands (Interpolate's, on a drive model).
PlanPoint InterpolateCollocation(const DriveModel& drive, const Collocation& c, double t);

}  // namespace cpdip::swingup
