#pragma once
/// @file
/// The rig's signal chain, piece by piece: encoders, measurement noise, the
/// eq 32 derivative filters, the actuator, and the disturbances. Each piece is
/// a small value type with an explicit state, stepped once per sample period.

#include <complex>
#include <cstdint>
#include <random>

#include "cpdip/core/types.hpp"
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
  double Read(double value) const;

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
  double Sample(double variance);

 private:
  double Uniform();  // in (0, 1)
  std::mt19937_64 gen_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

/// Eq 32's derivative filter H(s) = Wc^2 s / (s^2 + 2 zeta Wc s + Wc^2),
/// discretised at the sample period T by the bilinear (Tustin) transform
/// s = (2/T)(1 - z^-1)/(1 + z^-1). Tustin maps the stable s-plane onto the
/// unit disc (the filter stays stable and keeps its zero at DC, so a resting
/// position reads a zero rate exactly), and its only error is a known
/// frequency warp: H_d(e^{jwT}) = H(j (2/T) tan(wT/2)), 3e-4 relative at
/// 10 Hz with T = 1 ms. Direct form II transposed.
class DerivativeFilter {
 public:
  DerivativeFilter(double cutoff_hz, double damping, double period_s);
  /// Starts from rest at `position` (as if it had been there forever).
  void Reset(double position);
  /// Feeds one sample, returns the rate estimate.
  double Step(double position);
  /// The discrete frequency response at w (rad/s).
  std::complex<double> Response(double w_rad_s) const;
  double b0() const { return b0_; }

 private:
  double b0_, b2_, a1_, a2_;  // b1 = 0: the numerator is b0 (1 - z^-2)
  double s1_ = 0.0, s2_ = 0.0;
  double period_s_;
};

/// Saturation and the volts-to-force law of ActuatorParams.
struct Actuator {
  ActuatorParams params;
  /// The command after the +-max_voltage limit.
  double Saturate(double volts) const;
  /// The force on the cart for a saturated command and the cart speed.
  double Force(double volts_saturated, double cart_speed) const;
};

/// Periodic rectangular impulses added to the control signal (Fig 8) and a
/// force pulse on the cart. Times in s.
struct Disturbances {
  double impulse_amplitude_v = 0.0;  ///< 0: none
  double impulse_period_s = 4.0;
  double impulse_width_s = 0.2;
  double impulse_start_s = 2.0;  ///< the first impulse begins here
  double pulse_force_n = 0.0;    ///< 0: none
  double pulse_start_s = 1.0;
  double pulse_duration_s = 0.1;
  double VoltageAt(double t) const;
  double ForceAt(double t) const;
};

}  // namespace cpdip
