#include "cpdip/plant/sensors.hpp"

#include <fmt/format.h>

#include <cmath>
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

double Encoder::Counts(double value) const noexcept { return std::floor(value / resolution_); }

double Encoder::Read(double value) const noexcept { return Counts(value) * resolution_; }

double GaussianNoise::Uniform() noexcept {
  // 53 random bits, shifted off zero: (k + 0.5) / 2^53 lies in (0, 1)
  return (static_cast<double>(gen_() >> 11) + 0.5) * 0x1.0p-53;
}

double GaussianNoise::Sample(double variance) noexcept {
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

SensorModel::SensorModel(const Rig& rig, const Eigen::Vector3d& noise_variance, std::uint64_t seed)
    : channels_{SensorChannel{Encoder::Cart(rig.encoders), noise_variance[0]},
                SensorChannel{Encoder::Link(rig.encoders, rig.encoders.link1_counts_per_rev),
                              noise_variance[1]},
                SensorChannel{Encoder::Link(rig.encoders, rig.encoders.link2_counts_per_rev),
                              noise_variance[2]}},
      noise_(seed) {
  if (!(noise_variance.array() >= 0.0).all() || !noise_variance.allFinite()) {
    throw InputError("noise variances must be finite and >= 0");
  }
}

Eigen::Vector3d SensorModel::Read(const Eigen::Vector3d& q) noexcept {
  Eigen::Vector3d y;
  for (int i = 0; i < 3; ++i) y[i] = channels_[static_cast<std::size_t>(i)].Read(q[i], noise_);
  return y;
}

}  // namespace cpdip
