#pragma once
/// @file
/// What the controller reads each period: the sensors' reading.

#include <Eigen/Core>

#include "cpdip/core/types.hpp"

namespace cpdip {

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

}  // namespace cpdip
