#pragma once
/// @file
/// The sampled loop as the controller runs it, linearised about upright:
/// the rig (its drive folded in, its lag and dead time as states) sampled
/// with a zero-order hold at the controller's period, the controller's own
/// estimator (eq 32's filters as discretised, or the steady-state Kalman
/// filter's update), and u = -K (xh - x_ref). What a tuning change is
/// checked against before it reaches a running loop (loop/tuning.hpp).
///
/// Timing, as in every loop of the library: the reading y_k = C x_k at the
/// period's start, the command u_k from it in the same period (the
/// estimators' direct feedthrough), held over the period. The loop is
/// broken at the plant's input for the margins; the estimator keeps the
/// command it computed (the LQG convention, AnalyseLqg's).
///
/// Left out, stated: the command's range and slew limits, the encoders'
/// rounding, the rail's Coulomb friction (all nonlinear), and an EKF is
/// analysed as the steady-state Kalman filter it tends to about upright.

#include <Eigen/Core>
#include <vector>

#include "cpdip/control/analysis.hpp"
#include "cpdip/control/controller.hpp"

namespace cpdip {

/// The sampled plant with the drive's first-order lag (s; 0: none) and dead
/// time (whole periods; the command of period k acts from period k + d):
/// x_{k+1} = A x_k + B u_k on [plant; the lag's voltage if any; d shift
/// states], from the continuous A (n x n) and B (n x 1). InputError for a
/// negative or non-finite lag, a negative delay, mismatched sizes.
struct SampledDrivePlant {
  Eigen::MatrixXd A, B;
  Eigen::Index plant_states = 0;  ///< n: the first n states are the plant's
};
SampledDrivePlant SampledPlantWithDrive(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                        double lag_s, int delay_periods, double period_s);

/// An estimator as a discrete linear system: z_{k+1} = Ae z + Be y + Ee u,
/// xh_k = Ce z + De y (u: the command it computed this period).
struct LinearEstimator {
  Eigen::MatrixXd Ae, Be, Ee, Ce, De;
};
/// Eq 32's three filters as DerivativeFilter runs them (direct form II
/// transposed, two states each): xh = [y, H(y)].
LinearEstimator FiltersAsLinear(const FilterParams& filters, double period_s);
/// The steady-state Kalman filter's update as SteadyKalman runs it,
/// xh_k = M xh_{k-1} + L y_k + N u_{k-1} (states: xh_{k-1} and u_{k-1}).
LinearEstimator KalmanAsLinear(const EstimatorModel& model);
/// The ideal loop's: xh = the state itself (no states; needs C = I, which
/// AnalyseSampledLoop gives it by reading the plant's whole state).
LinearEstimator FullStateAsLinear();

struct SampledLoopAnalysis {
  std::vector<Pole> closed_loop_poles;  ///< z, rightmost first
  double spectral_radius = 0.0;         ///< the largest |z|; < 1: stable
  /// broken at the plant's input; the gain margins are where the largest
  /// |z| of the loop with its gain scaled reaches 1 (found by bisection on
  /// the eigenvalues, to 1e-9 of the factor; none past 1e4 or below 1e-4),
  /// the phase margin LoopMargins' (the frequency response)
  Margins margins;
  /// the open loop [plant with drive; estimator], u = -K_loop X
  Eigen::MatrixXd A, B, K_loop;
};

/// The loop of `K` with `estimator` on the sampled `plant` (positions
/// y = its first three states; full_state: all six).
SampledLoopAnalysis AnalyseSampledLoop(const SampledDrivePlant& plant,
                                       const LinearEstimator& estimator, const Gain& K,
                                       double period_s, bool full_state = false);

}  // namespace cpdip
