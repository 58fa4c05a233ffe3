#pragma once
/// @file
/// What a loop keeps of each period: the samples (optional) and a running
/// summary (ranges, RMS, settling, saturation), for the simulator and the
/// real-time runtime alike.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <optional>
#include <vector>

#include "cpdip/core/types.hpp"
#include "cpdip/core/units.hpp"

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
  /// One period: t, the state, the command written, the readings, the
  /// estimate, and whether the command was at a limit.
  void Add(double t, const State& x, double u, const Eigen::Vector3d& measured,
           const State& estimated, bool saturated);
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

// Inline: it runs every period.
inline void Recorder::Add(double t, const State& x, double u, const Eigen::Vector3d& measured,
                          const State& estimated, bool saturated) {
  if (s_.samples == 0) {
    s_.x_min = s_.x_max = x[0];
    s_.th1_min = s_.th1_max = x[1];
    s_.th2_min = s_.th2_max = x[2];
    s_.u_min = s_.u_max = u;
  }
  s_.x_min = std::min(s_.x_min, x[0]);
  s_.x_max = std::max(s_.x_max, x[0]);
  s_.th1_min = std::min(s_.th1_min, x[1]);
  s_.th1_max = std::max(s_.th1_max, x[1]);
  s_.th2_min = std::min(s_.th2_min, x[2]);
  s_.th2_max = std::max(s_.th2_max, x[2]);
  s_.u_min = std::min(s_.u_min, u);
  s_.u_max = std::max(s_.u_max, u);
  sx_ += x[0] * x[0];
  s1_ += x[1] * x[1];
  s2_ += x[2] * x[2];
  su_ += u * u;
  saturated_ += saturated ? 1 : 0;
  if (std::abs(x[0] - x_ref_[0]) >= 0.01 || std::abs(x[1] - x_ref_[1]) >= kRadPerDeg ||
      std::abs(x[2] - x_ref_[2]) >= kRadPerDeg) {
    last_outside_ = t;
    any_outside_ = true;
  }
  ++s_.samples;
  if (keep_) samples_.push_back(Sample{t, x, u, measured, estimated});
}

}  // namespace cpdip
