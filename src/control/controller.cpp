#include "cpdip/control/controller.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>

#include "cpdip/core/error.hpp"

namespace cpdip {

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

std::complex<double> DerivativeFilter::Response(double w) const {
  const std::complex<double> zi = std::exp(std::complex<double>(0.0, -w * period_s_));  // z^-1
  return b0_ * (1.0 - zi * zi) / (1.0 + a1_ * zi + a2_ * zi * zi);
}

ControllerParams ControllerParams::FromRig(const Rig& rig) {
  ControllerParams p;
  p.filters = rig.filters;
  p.max_voltage_v = rig.actuator.max_voltage_v;
  const EncoderParams& e = rig.encoders;
  const double x4 = e.quadrature ? 4.0 : 1.0;
  p.resolution << e.cart_travel_per_rev_m / (static_cast<double>(e.cart_counts_per_rev) * x4),
      2.0 * std::numbers::pi / (static_cast<double>(e.link1_counts_per_rev) * x4),
      2.0 * std::numbers::pi / (static_cast<double>(e.link2_counts_per_rev) * x4);
  const std::array<double, 3> zero = e.ZeroCounts();
  p.zero_counts << zero[0], zero[1], zero[2];
  return p;
}

void TrackingSchedule::Validate(double controller_period_s) const {
  const std::size_t n = u.size();
  if (n == 0 || K.size() != n || x.size() != n + 1) {
    throw InputError(fmt::format(
        "controller: tracking schedule with {} commands, {} gains and {} states: expected at "
        "least one command, as many gains and one state more",
        n, K.size(), x.size()));
  }
  if (period_s != controller_period_s) {
    throw InputError(
        fmt::format("controller: tracking schedule sampled every {} s, the controller every {} s: "
                    "expected the same period",
                    period_s, controller_period_s));
  }
  for (std::size_t k = 0; k <= n; ++k) {
    if (!x[k].allFinite() || (k < n && (!std::isfinite(u[k]) || !K[k].allFinite()))) {
      throw InputError(
          fmt::format("controller: tracking schedule sample {}: expected finite numbers", k));
    }
  }
}

void ControllerParams::Validate() const {
  if (!K.allFinite() || !x_ref.allFinite()) {
    throw InputError("controller: the gain K and the reference x_ref must be finite");
  }
  if (!(period_s > 0.0) || !(period_s <= 1.0)) {
    throw InputError(fmt::format(
        "controller: sample period {} s: expected a finite period > 0 and <= 1 s", period_s));
  }
  if (!(max_voltage_v > 0.0)) {
    throw InputError(
        fmt::format("controller: max voltage {} V: expected > 0 V (inf: no limit)", max_voltage_v));
  }
  if (!(max_slew_v_per_s > 0.0)) {
    throw InputError(fmt::format("controller: slew limit {} V/s: expected > 0 V/s (inf: no limit)",
                                 max_slew_v_per_s));
  }
  if (!(resolution.array() > 0.0).all() || !resolution.allFinite()) {
    throw InputError("controller: encoder resolutions must be finite and > 0");
  }
  if (!zero_counts.allFinite() || zero_counts != zero_counts.array().round().matrix()) {
    throw InputError("controller: the encoders' zero counts must be whole numbers");
  }
  const TestSignal& d = test_signal;
  if (!std::isfinite(d.impulse_amplitude_v) || !(d.impulse_period_s > 0.0) ||
      !std::isfinite(d.impulse_period_s) || !(d.impulse_width_s >= 0.0) ||
      !std::isfinite(d.impulse_width_s) || !std::isfinite(d.impulse_start_s)) {
    throw InputError(
        "controller: test signal: amplitude and start must be finite, period > 0, width >= 0");
  }
  if (tracking) tracking->Validate(period_s);
  if (full_state) return;  // no filters to check
  const double nyquist = 0.5 / period_s;
  const auto cutoff = [&](double fc, const char* which) {
    if (!(fc > 0.0) || !std::isfinite(fc)) {
      throw InputError(fmt::format(
          "controller: {} filter cutoff {} Hz: expected a finite value > 0", which, fc));
    }
    if (fc >= nyquist) {
      throw InputError(fmt::format(
          "controller: {} filter cutoff {} Hz is at or above the Nyquist frequency {} Hz of the "
          "{} s sample period: expected a cutoff below it (or a shorter period)",
          which, fc, nyquist, period_s));
    }
  };
  cutoff(filters.cart_cutoff_hz, "cart");
  cutoff(filters.link_cutoff_hz, "link");
  if (!(filters.damping > 0.0) || !std::isfinite(filters.damping)) {
    throw InputError(
        fmt::format("controller: filter damping {}: expected a finite value > 0", filters.damping));
  }
}

namespace {
const ControllerParams& Validated(const ControllerParams& p) {
  p.Validate();
  return p;
}
// the full-state loop has no filters; any valid filter stands in, unused
DerivativeFilter MakeFilter(const ControllerParams& p, double cutoff_hz) {
  return p.full_state ? DerivativeFilter(0.1, 1.0, 1.0)
                      : DerivativeFilter(cutoff_hz, p.filters.damping, p.period_s);
}
}  // namespace

Controller::Controller(const ControllerParams& params)
    : params_(Validated(params)),
      signal_(params_.test_signal.InPeriods(params_.period_s)),
      memory_{MakeFilter(params_, params_.filters.cart_cutoff_hz),
              MakeFilter(params_, params_.filters.link_cutoff_hz),
              MakeFilter(params_, params_.filters.link_cutoff_hz), 0.0} {}

}  // namespace cpdip
