#include "cpdip/sim/signal_chain.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>

#include "cpdip/core/error.hpp"

namespace cpdip {

Encoder::Encoder(double resolution) : resolution_(resolution) {
  if (!(resolution > 0.0) || !std::isfinite(resolution)) {
    throw InputError(fmt::format("encoder resolution {}: expected a finite value > 0", resolution));
  }
}

Encoder Encoder::Link(const EncoderParams& p, std::int64_t lines) {
  const double counts = static_cast<double>(lines) * (p.quadrature ? 4.0 : 1.0);
  return Encoder(2.0 * std::numbers::pi / counts);
}

Encoder Encoder::Cart(const EncoderParams& p) {
  const double counts = static_cast<double>(p.cart_counts_per_rev) * (p.quadrature ? 4.0 : 1.0);
  return Encoder(p.cart_travel_per_rev_m / counts);
}

double Encoder::Read(double value) const { return std::floor(value / resolution_) * resolution_; }

double GaussianNoise::Uniform() {
  // 53 random bits, shifted off zero: (k + 0.5) / 2^53 lies in (0, 1)
  return (static_cast<double>(gen_() >> 11) + 0.5) * 0x1.0p-53;
}

double GaussianNoise::Sample(double variance) {
  if (variance == 0.0) return 0.0;
  if (has_spare_) {
    has_spare_ = false;
    return spare_ * std::sqrt(variance);
  }
  const double r = std::sqrt(-2.0 * std::log(Uniform()));
  const double phi = 2.0 * std::numbers::pi * Uniform();
  spare_ = r * std::sin(phi);
  has_spare_ = true;
  return r * std::cos(phi) * std::sqrt(variance);
}

DerivativeFilter::DerivativeFilter(double cutoff_hz, double damping, double period_s)
    : period_s_(period_s) {
  if (!(cutoff_hz > 0.0) || !(damping > 0.0) || !(period_s > 0.0) || !std::isfinite(cutoff_hz) ||
      !std::isfinite(damping) || !std::isfinite(period_s)) {
    throw InputError(fmt::format(
        "derivative filter: cutoff {} Hz, damping {}, period {} s: expected finite values > 0",
        cutoff_hz, damping, period_s));
  }
  if (cutoff_hz >= 0.5 / period_s) {
    throw InputError(fmt::format(
        "derivative filter: cutoff {} Hz is at or above the Nyquist frequency {} Hz of the "
        "{} s sample period",
        cutoff_hz, 0.5 / period_s, period_s));
  }
  const double w = 2.0 * std::numbers::pi * cutoff_hz, k = 2.0 / period_s;
  // (K^2 + 2 zeta W K + W^2) + 2 (W^2 - K^2) z^-1 + (K^2 - 2 zeta W K + W^2) z^-2
  const double a0 = k * k + 2.0 * damping * w * k + w * w;
  b0_ = w * w * k / a0;
  b2_ = -b0_;
  a1_ = 2.0 * (w * w - k * k) / a0;
  a2_ = (k * k - 2.0 * damping * w * k + w * w) / a0;
}

void DerivativeFilter::Reset(double position) {
  // the steady state for a constant input u with y = 0: from y = b0 u + s1,
  // s1' = -a1 y + s2, s2' = b2 u - a2 y follows s1 = s2 = b2 u (and b2 = -b0)
  s1_ = s2_ = b2_ * position;
}

double DerivativeFilter::Step(double u) {
  const double y = b0_ * u + s1_;
  s1_ = -a1_ * y + s2_;
  s2_ = b2_ * u - a2_ * y;
  return y;
}

std::complex<double> DerivativeFilter::Response(double w) const {
  const std::complex<double> zi = std::exp(std::complex<double>(0.0, -w * period_s_));  // z^-1
  return b0_ * (1.0 - zi * zi) / (1.0 + a1_ * zi + a2_ * zi * zi);
}

double Actuator::Saturate(double volts) const {
  return std::clamp(volts, -params.max_voltage_v, params.max_voltage_v);
}

double Actuator::Force(double v, double cart_speed) const {
  if (params.model == ActuatorModel::kSpeed) {
    return params.speed_loop_gain * (params.speed_per_volt * v - cart_speed);
  }
  return params.newton_per_volt * v;
}

double Disturbances::VoltageAt(double t) const {
  if (impulse_amplitude_v == 0.0 || t < impulse_start_s) return 0.0;
  const double phase = std::fmod(t - impulse_start_s, impulse_period_s);
  return phase < impulse_width_s ? impulse_amplitude_v : 0.0;
}

double Disturbances::ForceAt(double t) const {
  if (pulse_force_n == 0.0) return 0.0;
  return (t >= pulse_start_s && t < pulse_start_s + pulse_duration_s) ? pulse_force_n : 0.0;
}

}  // namespace cpdip
