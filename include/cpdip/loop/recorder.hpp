#pragma once
/// @file
/// What a loop keeps of each period: the samples (optional) and a running
/// summary (ranges, RMS, settling, saturation), for the simulator and the
/// real-time runtime alike.

#include <Eigen/Core>
#include <cstddef>
#include <optional>
#include <vector>

#include "cpdip/core/types.hpp"

namespace cpdip {

/// One sample period: the state at t (the true state in a simulation), the
/// command held from t, what the sensors read and what the controller
/// estimated.
struct Sample {
  double t = 0.0;
  State x = State::Zero();
  double u = 0.0;  ///< the command written, V (0 when the supervisor holds it)
  Eigen::Vector3d measured = Eigen::Vector3d::Zero();
  State estimated = State::Zero();
};

struct SimulationSummary {
  double x_min = 0, x_max = 0, th1_min = 0, th1_max = 0, th2_min = 0, th2_max = 0;
  double u_min = 0, u_max = 0;
  double x_rms = 0, th1_rms = 0, th2_rms = 0, u_rms = 0;
  /// from when on |x - x_ref| < 10 mm and |th1|, |th2| < 1 deg to the end
  std::optional<double> settling_time_s;
  double saturated_fraction = 0.0;  ///< share of periods with the command at a limit
  long samples = 0;
};

/// Keeps every sample (when asked to) and the summary's running sums.
class Recorder {
 public:
  /// `keep`: store the samples; `reserve`: how many to expect (no
  /// reallocation in the loop up to that many).
  Recorder(bool keep, std::size_t reserve, const State& x_ref);
  void Add(const Sample& s, bool saturated);
  /// The summary; the settling time only for a run that did not fall.
  SimulationSummary Finish(bool fell, double period_s) const;
  std::vector<Sample>& samples() { return samples_; }

 private:
  bool keep_;
  State x_ref_;
  std::vector<Sample> samples_;
  SimulationSummary s_;
  double sx_ = 0, s1_ = 0, s2_ = 0, su_ = 0;
  double last_outside_ = 0.0;
  bool any_outside_ = false;
  long saturated_ = 0;
};

}  // namespace cpdip
