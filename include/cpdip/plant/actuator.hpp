#pragma once
/// @file
/// From the command to the cart: the servo drive's volts-to-force law, and a
/// force pulse pushing the cart (a disturbance from outside the loop).

#include <algorithm>

#include "cpdip/model/rig.hpp"

namespace cpdip {

/// The drive's law of ActuatorParams. The command arrives already limited
/// by the controller (the DAC's +-10 V).
struct Actuator {
  ActuatorParams params;
  /// The force on the cart, N, for a command (V) and the cart speed (m/s):
  /// force mode newton_per_volt * u; speed mode, a proportional velocity loop,
  /// speed_loop_gain * (speed_per_volt * u - xd); either limited to
  /// +-force_limit. The speed loop alone on a cart of mass M with viscous
  /// friction c is first order: time constant M / (speed_loop_gain + c),
  /// bandwidth (speed_loop_gain + c) / (2 pi M).
  double Force(double volts, double cart_speed) const noexcept {
    return params.Force(volts, cart_speed);
  }
  /// Whether the force depends on the state (the speed mode does).
  bool DependsOnState() const { return params.model == ActuatorModel::kSpeed; }
};

/// A rectangular force pulse on the cart, N, from start for duration (s);
/// 0 N: none.
struct ForcePulse {
  double force_n = 0.0;
  double start_s = 1.0;
  double duration_s = 0.1;
  double ForceAt(double t) const noexcept {
    if (force_n == 0.0) return 0.0;
    return (t >= start_s && t < start_s + duration_s) ? force_n : 0.0;
  }
};

}  // namespace cpdip
