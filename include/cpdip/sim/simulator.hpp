#pragma once
/// @file
/// The sampled-data simulation of the rig: the nonlinear plant integrated by
/// classical RK4 (a fixed number of sub-steps per sample period; adaptive
/// Dormand-Prince as an option, for accuracy checks), and once per period the
/// signal chain and the controller
///
///   y_k   = encoders(x(t_k)) + noise_k                  (x, th1, th2)
///   xh_k  = [y_k, derivative filters (eq 32) of y]      (the estimate)
///   u_k   = sat(-K (xh_k - x_ref) + d(t_k))             (V, held for the period)
///   F(t)  = actuator(u_k, xd) + pulse(t_k)              (N on the cart)
///
/// With `ideal`, the loop is exact full-state feedback: xh_k = x(t_k), no
/// saturation, no disturbance (for checking against other tools).
///
/// A run ends early, with `fell` and the time, when |th1| or the top link's
/// absolute angle |th1 + th2| passes the angle limit, the cart leaves the rail,
/// or the state stops being finite; nothing after that is recorded.

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "cpdip/core/types.hpp"
#include "cpdip/model/rig.hpp"
#include "cpdip/sim/signal_chain.hpp"

namespace cpdip {

enum class PlantForm { kEulerLagrange, kBraytonMoser };

/// How the plant is integrated over each period (the command held).
enum class Integrator {
  kRk4,            ///< classical RK4, `substeps` fixed steps: the fast default
  kDormandPrince,  ///< adaptive Dormand-Prince 5(4) to rtol 1e-10: for accuracy checks
};

struct SimulationConfig {
  Rig rig = DefaultRig();
  Eigen::Matrix<double, 1, 6> K = Eigen::Matrix<double, 1, 6>::Zero();  ///< u = -K (xh - x_ref)
  State x_ref = State::Zero();
  State x0 = State::Zero();
  double duration_s = 10.0;
  double period_s = 1e-3;  ///< controller sample period Ts
  int substeps = 4;        ///< RK4 steps per period
  bool ideal = false;
  PlantForm plant = PlantForm::kEulerLagrange;
  Integrator integrator = Integrator::kRk4;
  Eigen::Vector3d noise_variance = Eigen::Vector3d::Zero();  ///< m^2, rad^2, rad^2
  Disturbances disturbances;
  std::uint64_t seed = 1;
  double angle_limit_rad = 0.5235987755982988;  ///< 30 deg
  double rail_limit_m = 0.5;                    ///< |x| beyond this: off the rail
  bool record = true;                           ///< keep every sample
};

/// One sample period: the true state at t, the command held from t, what the
/// sensors read and what the controller estimated.
struct Sample {
  double t = 0.0;
  State x = State::Zero();
  double u = 0.0;  ///< saturated command, V
  Eigen::Vector3d measured = Eigen::Vector3d::Zero();
  State estimated = State::Zero();
};

struct SimulationSummary {
  double x_min = 0, x_max = 0, th1_min = 0, th1_max = 0, th2_min = 0, th2_max = 0;
  double u_min = 0, u_max = 0;
  double x_rms = 0, th1_rms = 0, th2_rms = 0, u_rms = 0;
  /// from when on |x - x_ref| < 10 mm and |th1|, |th2| < 1 deg to the end
  std::optional<double> settling_time_s;
  double saturated_fraction = 0.0;  ///< share of periods with |u| at the limit
  long samples = 0;
};

struct SimulationResult {
  bool fell = false;
  std::optional<double> fell_at_s;
  std::string fell_reason;
  SimulationSummary summary;
  std::vector<Sample> trajectory;  ///< empty unless config.record
};

/// Validates the configuration (InputError naming what is wrong) and runs it.
SimulationResult Simulate(const SimulationConfig& config);

/// Runs every configuration, on `threads` threads (0: all cores); results in
/// the order given. Each run has its own generator, so the results do not
/// depend on the number of threads. Ideal Euler-Lagrange RK4 runs go four at a
/// time through a lockstep loop (docs/simulation.md) that gives each exactly
/// the result Simulate gives it alone.
std::vector<SimulationResult> SimulateBatch(const std::vector<SimulationConfig>& configs,
                                            int threads = 0);

/// The paper's eq 31 gains, tuned on the rig.
Eigen::Matrix<double, 1, 6> PaperEq31Gain();

/// Built-in scenarios: "fig3", "fig6", "fig7", "fig7-literal", "fig8"
/// (with the eq 31 gains). Throws InputError naming the presets otherwise.
SimulationConfig Preset(const std::string& name);
/// Each preset's assumptions, printed with its results.
std::vector<std::string> PresetAssumptions(const std::string& name);
std::vector<std::string> PresetNames();

}  // namespace cpdip
