#include "cpdip/loop/recorder.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace cpdip {

Recorder::Recorder(bool keep, std::size_t reserve, const State& x_ref)
    : keep_(keep), x_ref_(x_ref) {
  if (keep_) samples_.reserve(reserve);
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
