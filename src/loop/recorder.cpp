#include "cpdip/loop/recorder.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace cpdip {

Recorder::Recorder(bool keep, std::size_t reserve, const State& x_ref)
    : keep_(keep), x_ref_(x_ref) {
  if (keep_) samples_.reserve(reserve);
}

void Recorder::Add(const Sample& p, bool saturated) {
  constexpr double kDeg = std::numbers::pi / 180.0;
  const State& x = p.x;
  const double u = p.u;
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
  if (std::abs(x[0] - x_ref_[0]) >= 0.01 || std::abs(x[1] - x_ref_[1]) >= kDeg ||
      std::abs(x[2] - x_ref_[2]) >= kDeg) {
    last_outside_ = p.t;
    any_outside_ = true;
  }
  ++s_.samples;
  if (keep_) samples_.push_back(p);
}

SimulationSummary Recorder::Finish(bool fell, double period_s) const {
  SimulationSummary s = s_;
  const double n = static_cast<double>(std::max<long>(1, s.samples));
  s.x_rms = std::sqrt(sx_ / n);
  s.th1_rms = std::sqrt(s1_ / n);
  s.th2_rms = std::sqrt(s2_ / n);
  s.u_rms = std::sqrt(su_ / n);
  s.saturated_fraction = static_cast<double>(saturated_) / n;
  if (!fell) s.settling_time_s = any_outside_ ? last_outside_ + period_s : 0.0;
  return s;
}

}  // namespace cpdip
