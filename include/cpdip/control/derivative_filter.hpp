#pragma once
/// @file
/// Eq 32's derivative filter, the velocity estimator of the rig's computer.

#include <complex>

namespace cpdip {

/// Eq 32's derivative filter H(s) = Wc^2 s / (s^2 + 2 zeta Wc s + Wc^2),
/// discretised at the sample period T by the bilinear (Tustin) transform
/// s = (2/T)(1 - z^-1)/(1 + z^-1). Tustin maps the stable s-plane onto the
/// unit disc (the filter stays stable and keeps its zero at DC, so a resting
/// position reads a zero rate exactly), and its only error is a known
/// frequency warp: H_d(e^{jwT}) = H(j (2/T) tan(wT/2)), 3e-4 relative at
/// 10 Hz with T = 1 ms. Direct form II transposed.
///
/// The coefficients are fixed at construction; the two delay states are the
/// filter's working memory (Reset, Step). Step is noexcept and allocation-free.
class DerivativeFilter {
 public:
  /// Throws InputError unless 0 < cutoff_hz < 0.5 / period_s (Nyquist),
  /// damping > 0 and period_s > 0, all finite.
  DerivativeFilter(double cutoff_hz, double damping, double period_s);
  /// Starts from rest at `position` (as if it had been there forever).
  void Reset(double position) noexcept {
    // the steady state for a constant input u with y = 0: from y = b0 u + s1,
    // s1' = -a1 y + s2, s2' = b2 u - a2 y follows s1 = s2 = b2 u (and b2 = -b0)
    s1_ = s2_ = b2_ * position;
  }
  /// As if `offset + slope (t - t_next)` had been added to every past input
  /// (t_next the next sample's time; slope per second): the memory of that
  /// affine input in steady state added to the filter's, so that the next
  /// output moves by `slope` and nothing rings. A tracked reference that
  /// changes (a replanned schedule) shifts the tracking error by as much.
  void Shift(double offset, double slope_per_s) noexcept {
    // for u_j = a + s T j forever the output is ys = 2 b0 s T / (1 + a1 + a2)
    // (= s up to Tustin's warp) and, after sample j, s1 = b2 u_(j-1) -
    // (a1 + a2) ys, s2 = b2 u_j - a2 ys (from the recursion with y = ys)
    const double step = slope_per_s * period_s_;
    const double ys = 2.0 * b0_ * step / (1.0 + a1_ + a2_);
    s1_ += b2_ * (offset - 2.0 * step) - (a1_ + a2_) * ys;
    s2_ += b2_ * (offset - step) - a2_ * ys;
  }
  /// Feeds one sample, returns the rate estimate.
  double Step(double u) noexcept {
    const double y = b0_ * u + s1_;
    s1_ = -a1_ * y + s2_;
    s2_ = b2_ * u - a2_ * y;
    return y;
  }
  /// The discrete frequency response at w (rad/s).
  std::complex<double> Response(double w_rad_s) const;
  /// The coefficients of y_k = b0 u_k + b2 u_{k-2} - a1 y_{k-1} - a2 y_{k-2}
  /// (b1 = 0), for code generated from this filter (codegen/controller.hpp).
  double b0() const { return b0_; }
  double b2() const { return b2_; }
  double a1() const { return a1_; }
  double a2() const { return a2_; }

 private:
  double b0_, b2_, a1_, a2_;  // b1 = 0: the numerator is b0 (1 - z^-2)
  double s1_ = 0.0, s2_ = 0.0;
  double period_s_;
};

}  // namespace cpdip
