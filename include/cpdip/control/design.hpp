#pragma once
/// @file
/// The design path as one function: a named linear model of the rig gives
/// A, B (continuous, or sampled with a zero-order hold), LQR gives K and P (or
/// a given K is analysed), and the analysis of lqr.hpp/analysis.hpp gives the
/// closed-loop poles, margins, controllability and the cost-to-go
/// \f$x_0^T P x_0\f$. u = -K x throughout.
///
/// Coordinates: each model has its own state (the circuits' charges and
/// currents, the mechanical state for "el"), mapped to the mechanical state
/// [x, th1, th2, xd, th1d, th2d] by \f$x_{mech} = S x_{model}\f$, S =
/// `to_mechanical`. A gain K on the model's state acts on the mechanical one
/// as \f$K S^{-1}\f$.
///
/// This is the one place that turns a model name into a gain: `cpdip lqr`,
/// `cpdip reproduce` and a scenario file's [controller] all call it.

#include <Eigen/Core>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "cpdip/control/analysis.hpp"
#include "cpdip/model/rig.hpp"

namespace cpdip {

/// A linear plant for design: A, B in the model's coordinates and x_mech = to_mechanical * x_model.
struct DesignModel {
  std::string name;  ///< "el", "paper-circuit", "exact-circuit"
  Eigen::MatrixXd A, B, to_mechanical;
};

/// "el" (EulerLagrangeModel(rig).Linearize(kUpright)), "paper-circuit"
/// (PaperCircuit(rig), eqs 22-23 as printed), "exact-circuit"
/// (ExactCircuit(EulerLagrangeModel(rig), kUpright)). Throws InputError
/// "WHAT NAME: expected ..." naming the three otherwise; `what` names the
/// option or key the name came from ("--model", "controller.model").
DesignModel MakeDesignModel(const Rig& rig, std::string_view name,
                            std::string_view what = "--model");

/// The model with the drive's law (the rig's ActuatorParams in `mode`) folded
/// in, so that its input is the command in volts: force mode B newton_per_volt;
/// speed mode, F = speed_loop_gain (speed_per_volt u - xd), A + B dF/dx (the
/// loop's damping on the mechanical xd) and B dF/du. The force limit is left
/// out (a linear model). The name gains "+force" or "+speed".
DesignModel WithDrive(const DesignModel& model, const ActuatorParams& drive, ActuatorModel mode);
/// "force" or "speed"; InputError naming `what` otherwise.
ActuatorModel ParseActuatorModel(std::string_view text, std::string_view what);

struct DesignRequest {
  Eigen::MatrixXd Q, R;  ///< weights on the model's state (n x n) and the input (1 x 1)
  /// design on the zero-order-hold plant at period_s (MATLAB dlqr on c2d)
  bool discrete = false;
  double period_s = 1e-3;  ///< sample period, s (> 0); used only when discrete
  /// analyse this K (1 x n, model coordinates) instead of designing one
  std::optional<Eigen::MatrixXd> given_gain;
  /// the drive's first-order lag (s) and dead time (whole periods) on the
  /// model's input (the rig's actuator.lag_s and delay_s); when discrete
  /// and either is not 0, the report adds the sampled loop with them
  /// (DesignReport::drive_dynamics). The design itself leaves them out.
  double lag_s = 0.0;
  int delay_periods = 0;
  Eigen::VectorXd x0;  ///< initial state for the cost-to-go, model coordinates (n)
};

/// The sampled closed loop with the drive's lag and dead time, under the
/// design's K: the plant's state, the lag's voltage v (dv/dt = (w - v) /
/// lag_s on the input w the dead time lets through; the plant's input is
/// v) sampled with a zero-order hold, and the dead time's d commands as d
/// shift states (the command of period k acts through period k + d); u =
/// -K x on the plant's state alone, as the controller runs.
struct DriveDynamicsLoop {
  double lag_s = 0.0;
  int delay_periods = 0;
  Eigen::MatrixXd A, B, K;  ///< the augmented open loop (n + lagged + d states) and K padded
  std::vector<Pole> closed_loop_poles;  ///< of A - B K (z), rightmost first
  double spectral_radius = 0.0;         ///< the largest |z|
  Margins margins;                      ///< at the command, the lag and dead time inside the loop
};
/// Throws InputError for a negative or non-finite lag, a negative delay, or
/// a K of the wrong size.
DriveDynamicsLoop SampledLoopWithDrive(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                                       const Eigen::MatrixXd& K, double lag_s, int delay_periods,
                                       double period_s);

/// A design (or a given K) and its analysis; the fields of `cpdip lqr --json`.
struct DesignReport {
  std::string model;               ///< the DesignModel's name
  bool discrete = false;           ///< K is for the sampled plant
  std::optional<double> period_s;  ///< the sample period when discrete
  Eigen::MatrixXd Q, R;            ///< the weights used
  bool designed = false;           ///< K from LQR (false: the given K)
  /// of the CARE (continuous) or DARE (discrete); empty for a given K
  std::optional<double> riccati_relative_residual;
  Eigen::MatrixXd K;  ///< 1 x n, model coordinates
  Eigen::Matrix<double, 1, 6> K_mechanical = Eigen::Matrix<double, 1, 6>::Zero();  ///< K S^-1
  /// the Riccati solution, or the cost matrix of the given K; empty when
  /// that K does not stabilise (infinite cost)
  std::optional<Eigen::MatrixXd> P;
  std::vector<Pole> closed_loop_poles;    ///< of A - B K (z when discrete), rightmost first
  Margins margins;                        ///< at the plant input
  ControllabilityReport controllability;  ///< of (A, B), sampled when discrete
  Eigen::VectorXd x0;                     ///< as requested, model coordinates
  std::optional<double> cost_to_go;       ///< x0' P x0; empty when P is
  /// the loop with the drive's lag and dead time (DesignRequest), when
  /// discrete and either is not 0
  std::optional<DriveDynamicsLoop> drive_dynamics;
};

/// Designs (or takes) K on the model, continuous or sampled at
/// request.period_s, and analyses it. Throws InputError for mismatched sizes
/// or a bad period, NumericalError when the Riccati equation has no
/// trustworthy stabilising solution.
DesignReport DesignAndAnalyse(const DesignModel& model, const DesignRequest& request);

/// The gain on the mechanical state [x, th1, th2, xd, th1d, th2d] of an LQR design on the named
/// model, continuous or sampled with a zero-order hold at period_s: what a scenario file's
/// [controller] asks for. Bit for bit the K_mechanical of DesignAndAnalyse (and `cpdip lqr --json`)
/// for the same model, weights and period; the model name is checked with
/// what = "--model".
/// `drive`: the rig's drive folded into the model first (WithDrive).
Eigen::Matrix<double, 1, 6> DesignGain(const Rig& rig, std::string_view model,
                                       const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R,
                                       bool discrete, double period_s,
                                       std::optional<ActuatorModel> drive = std::nullopt);

}  // namespace cpdip
