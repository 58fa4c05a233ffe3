#pragma once
/// @file
/// The rig's computer, once per sample period: what the DS1103 ran in the
/// paper's Section 4 (Fig 5's Simulink model), as one component that the
/// simulator and a real-time loop both call.
///
/// Each period k, with the encoder readings y_k = [x, th1, th2] (m, rad):
///
///   xh_k = [y_k, H(y)_k]                         the estimate (eq 32 filters on y)
///   v_k  = -K (xh_k - x_ref) + d(t_k)            d: an optional test signal (Fig 8)
///   u_k  = sat_{+-Umax}(slew(v_k, u_{k-1}))      V, held for the period
///
/// u = -K x as in MATLAB, python-control and Drake; the state order is
/// [x, th1, th2, xd, th1d, th2d] (docs/CONVENTIONS.md). With
/// `full_state`, the measurement carries the whole state and xh_k is that
/// state (the ideal loop: same law, no filters).
///
/// Constant parameters (ControllerParams, validated once) are apart from the
/// working memory (the filters' states and the last command), as in MuJoCo's
/// mjModel/mjData: Reset() clears the memory, Step() is noexcept and
/// allocation-free, so a real-time thread may call it.

#include <Eigen/Core>
#include <cstdint>
#include <limits>

#include "cpdip/control/derivative_filter.hpp"
#include "cpdip/core/types.hpp"
#include "cpdip/model/rig.hpp"

namespace cpdip {

/// The gain of u = -K (x - x_ref) on [x, th1, th2, xd, th1d, th2d].
using Gain = Eigen::Matrix<double, 1, 6>;

/// One reading of the rig's sensors, stamped with the time it was taken.
struct Measurement {
  double t_s = 0.0;  ///< when the encoders were read, s (the plant's clock)
  /// x (m), th1, th2 (rad); or, with `in_counts`, the three encoders' counts
  Eigen::Vector3d positions = Eigen::Vector3d::Zero();
  bool in_counts = false;
  /// The whole state, for the ideal full-state loop (a simulated plant only).
  State full_state = State::Zero();
  bool has_full_state = false;
  /// false: the plant says this reading is not to be trusted (a lost link,
  /// an encoder fault); the supervisor trips on it.
  bool healthy = true;
};

/// Periodic rectangular impulses added to the command before its limit, as
/// the paper's Fig 8 test added them on the DS1103. Times in s; 0 V: none.
struct TestSignal {
  double impulse_amplitude_v = 0.0;
  double impulse_period_s = 4.0;
  double impulse_width_s = 0.2;
  double impulse_start_s = 2.0;  ///< the first impulse begins here
  /// The signal at time t: the amplitude while fmod(t - start, period) < width.
  double VoltageAt(double t) const noexcept;
};

/// Everything constant about the controller. Units in the names, SI inside.
struct ControllerParams {
  Gain K = Gain::Zero();        ///< u = -K (xh - x_ref), V per SI state unit
  State x_ref = State::Zero();  ///< the state to hold
  double period_s = 1e-3;       ///< sample period Ts (the paper's 1 ms)
  FilterParams filters;         ///< eq 32: cutoffs (Hz) and damping of the rate estimators
  /// The command's limit, V (the DAC's +-10 V); +inf: none (the ideal loop).
  double max_voltage_v = 10.0;
  /// The command's largest change per second, V/s; +inf: none.
  double max_slew_v_per_s = std::numeric_limits<double>::infinity();
  /// The measurement is the full state: no filters, xh = x (the ideal loop).
  bool full_state = false;
  /// metres or radians per count of each encoder, for measurements in counts
  Eigen::Vector3d resolution = Eigen::Vector3d::Ones();
  TestSignal test_signal;

  /// The rig's part of the controller: its [filters], [actuator] max_voltage
  /// and the encoders' resolutions; K = 0, x_ref = 0, Ts = 1 ms.
  static ControllerParams FromRig(const Rig& rig);
  /// Throws InputError naming the field, the value and what is expected:
  /// finite K and x_ref, 0 < Ts <= 1 s, max voltage and slew > 0, positive
  /// resolutions, a valid test signal, and (unless full_state) filters with
  /// 0 < fc < 0.5/Ts (Nyquist), damping > 0.
  void Validate() const;
};

/// What one step gives: the command, the estimate it came from, and whether
/// a limit (range or slew) cut it.
struct ControllerOutput {
  double u_v = 0.0;
  State estimate = State::Zero();
  bool saturated = false;
};

class Controller {
 public:
  /// Validates the parameters (InputError) and derives the filters.
  explicit Controller(const ControllerParams& params);
  const ControllerParams& params() const { return params_; }

  /// Clears the working memory: the filters start at rest on `first` (as if
  /// the rig had stood there forever), the last command is 0 V.
  void Reset(const Measurement& first) noexcept;
  /// One sample period: the estimate, the law, the limits.
  ControllerOutput Step(const Measurement& m) noexcept;

  /// The law alone: -K (xh - x_ref), before any limit. The ideal loop and
  /// Step evaluate exactly this expression.
  static double Law(const ControllerParams& p, const State& xh) noexcept {
    return -(p.K * (xh - p.x_ref))(0, 0);
  }

 private:
  Eigen::Vector3d Positions(const Measurement& m) const noexcept;

  const ControllerParams params_;
  // working memory
  struct Memory {
    DerivativeFilter x, th1, th2;
    double last_u_v = 0.0;
  } memory_;
};

}  // namespace cpdip
