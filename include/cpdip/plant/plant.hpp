#pragma once
/// @file
/// The plant interface of the loop, ros2_control's read/write cycle: once per
/// period the loop reads a timestamped measurement, the controller computes a
/// command, and the loop writes it. A simulated plant also advances by dt;
/// a real one (a rig on the network, hardware) moves by itself.

#include "cpdip/control/controller.hpp"

namespace cpdip {

class Plant {
 public:
  virtual ~Plant() = default;
  /// The sensors now: positions (or counts), the time they were read, and
  /// whether the plant vouches for them (`healthy`).
  virtual Measurement Read() = 0;
  /// The command, V, applied from now until the next Write.
  virtual void Write(double u_v) = 0;
};

}  // namespace cpdip
