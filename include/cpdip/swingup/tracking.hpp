#pragma once
/// @file
/// Tracking a swing-up plan: the time-varying LQR along it.
///
/// At each 1 ms sample k of the plan the model with its drive is linearised
/// about the planned state and command, x_{k+1} - x_plan_{k+1} ~ Phi_k (x_k -
/// x_plan_k) + Gamma_k (u_k - u_plan_k), Phi_k and Gamma_k the zero-order
/// hold of (A_k, B_k) = (df/dx, df/du) over one period; the discrete Riccati
/// recursion runs backwards from the upright sampled LQR's P,
///
///   K_k = (R + Gamma_k' P_{k+1} Gamma_k)^-1 Gamma_k' P_{k+1} Phi_k
///   P_k = Q + Phi_k' P_{k+1} (Phi_k - Gamma_k K_k),
///
/// and u_k = u_plan_k - K_k (xh_k - x_plan_k) tracks the plan (Drake's
/// time-varying LQR; Graichen, Treuer and Zeitz 2007's feedback).

#include <memory>

#include "cpdip/control/controller.hpp"
#include "cpdip/core/types.hpp"
#include "cpdip/model/rig.hpp"
#include "cpdip/swingup/dynamics.hpp"
#include "cpdip/swingup/plan.hpp"

namespace cpdip::swingup {

/// The tracking's weights: the paper's Q and R unless changed (u in V).
struct TrackingWeights {
  Matrix6 Q;
  double R = 0.0;
  static TrackingWeights Paper();
};

/// A = df/dx, B = df/du of the drive model at (x, u), exact (AutoDiff).
struct Linearization {
  Matrix6 A;
  Vector6 B;
};
Linearization Linearize(const DriveModel& model, const State& x, double u);

/// The schedule of a feasible plan for the controller: the plan's states
/// and commands, the time-varying gains and the linearisation they came
/// from (Phi_k, Gamma_k: what the Kalman filter along the plan predicts
/// with), sampled at the plan's period.
/// P at the plan's end: the upright sampled LQR's (the same Q, R, period).
/// Throws InputError for an infeasible plan or weights that are not finite,
/// Q not symmetric positive semidefinite or R <= 0.
/// (Not yet shared: the caller may set its estimator before handing it on.)
std::shared_ptr<TrackingSchedule> TrackPlan(const Rig& rig, const Plan& plan,
                                            const TrackingWeights& weights);

/// The terminal P of TrackPlan: the DARE of the upright linearisation's
/// zero-order hold at `period_s`.
Matrix6 UprightCostToGo(const Rig& rig, const TrackingWeights& weights, double period_s);

}  // namespace cpdip::swingup
