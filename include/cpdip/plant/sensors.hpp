#pragma once
/// @file
/// The rig's sensors: incremental encoders and measurement noise, in one
/// model that the simulated plant and the synthetic swings of identification
/// both use. A channel reads a true value v as
///
///   y = floor(v / r) r + n,   n ~ N(0, sigma^2)
///
/// the encoder's whole counts first, then the noise the paper's Fig 7 test
/// added to the *measured* signals.

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <optional>
#include <random>

#include "cpdip/model/rig.hpp"

namespace cpdip {

/// An incremental encoder: the reading is the whole number of counts passed,
/// times the resolution (floor: a count registers once its edge is crossed).
/// resolution = 2 pi / (lines x 4 if quadrature) rad, or, for the cart, the
/// travel per revolution over the counts per revolution (m).
class Encoder {
 public:
  explicit Encoder(double resolution);
  /// Link encoders (rad) and the cart's (m) from the rig.
  static Encoder Link(const EncoderParams& p, std::int64_t lines);
  static Encoder Cart(const EncoderParams& p);
  double resolution() const { return resolution_; }
  double Read(double value) const noexcept;
  /// The whole counts of a reading (floor(value / resolution)).
  double Counts(double value) const noexcept;

 private:
  double resolution_;
};

/// Gaussian white noise, reproducible bit for bit: Box-Muller on the 53-bit
/// uniforms of std::mt19937_64, whose output sequence the C++ standard fixes
/// (std::normal_distribution's is implementation-defined).
class GaussianNoise {
 public:
  explicit GaussianNoise(std::uint64_t seed) : gen_(seed) {}
  /// A sample with variance `variance` (0: exactly 0, no draw).
  double Sample(double variance) noexcept;

 private:
  double Uniform() noexcept;  // in (0, 1)
  std::mt19937_64 gen_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

/// One measured signal: an optional encoder, then additive noise.
struct SensorChannel {
  std::optional<Encoder> encoder;  ///< none: the value is not quantised
  double noise_variance = 0.0;     ///< of the additive noise (SI units squared)
  /// floor-quantised, then the noise drawn from `noise` added
  double Read(double value, GaussianNoise& noise) const noexcept {
    const double q = encoder ? encoder->Read(value) : value;
    return q + noise.Sample(noise_variance);
  }
};

/// The rig's three sensors (cart, link 1, link 2) and their noise source.
/// Read draws the channels' noise in the order x, th1, th2.
class SensorModel {
 public:
  /// The rig's encoders, with the given noise variances (m^2, rad^2, rad^2).
  SensorModel(const Rig& rig, const Eigen::Vector3d& noise_variance, std::uint64_t seed);
  Eigen::Vector3d Read(const Eigen::Vector3d& q) noexcept;

 private:
  std::array<SensorChannel, 3> channels_;
  GaussianNoise noise_;
};

}  // namespace cpdip
