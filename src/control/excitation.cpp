#include "cpdip/control/excitation.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "cpdip/core/error.hpp"
#include "cpdip/core/splitmix.hpp"

namespace cpdip {

std::string_view ToString(ExcitationKind kind) {
  switch (kind) {
    case ExcitationKind::kChirp:
      return "chirp";
    case ExcitationKind::kPrbs:
      return "prbs";
    case ExcitationKind::kMultisine:
      return "multisine";
  }
  return "";
}

namespace {
constexpr double kMaxSamples = 1e7;
constexpr int kMaxLines = 64;
constexpr double kPrbsClockPerF1 = 2.5;
}  // namespace

void ExcitationSpec::Validate(double period_s) const {
  if (!(period_s > 0.0) || !std::isfinite(period_s)) {
    throw InputError(fmt::format("excitation: period {} s: expected > 0", period_s));
  }
  if (!std::isfinite(amplitude_v) || !(amplitude_v >= 0.0) || amplitude_v > 1e4) {
    throw InputError(
        fmt::format("excitation.amplitude_v = {}: expected 0 to 1e4 V (0: none)", amplitude_v),
        "amplitude_v");
  }
  const double nyquist = 0.5 / period_s;
  if (!(f0_hz > 0.0) || !(f1_hz > f0_hz) || !(f1_hz <= nyquist) || !std::isfinite(f1_hz)) {
    throw InputError(
        fmt::format(
            "excitation.band_hz = [{}, {}]: expected 0 < f0 < f1 <= {} Hz (the Nyquist frequency "
            "at the {} s period)",
            f0_hz, f1_hz, nyquist, period_s),
        "f0_hz");
  }
  if (!std::isfinite(start_s) || !(start_s >= 0.0) || start_s > 1e6) {
    throw InputError(fmt::format("excitation.start_s = {}: expected 0 to 1e6 s", start_s),
                     "start_s");
  }
  if (!std::isfinite(duration_s) || !(duration_s * f0_hz >= 1.0) ||
      !(duration_s / period_s <= kMaxSamples)) {
    throw InputError(fmt::format("excitation.duration_s = {}: expected at least one cycle of f0 "
                                 "({} s) and at most {:.0e} "
                                 "periods",
                                 duration_s, 1.0 / f0_hz, kMaxSamples),
                     "duration_s");
  }
  if (kind == ExcitationKind::kMultisine &&
      std::floor(f1_hz * duration_s) < std::max(1.0, std::ceil(f0_hz * duration_s))) {
    throw InputError(
        fmt::format(
            "excitation.band_hz = [{}, {}]: a multisine needs a whole number of cycles over "
            "duration_s = {} s within the band; widen the band or lengthen the duration",
            f0_hz, f1_hz, duration_s),
        "f0_hz");
  }
}

std::shared_ptr<const Excitation> MakeExcitation(const ExcitationSpec& spec, double period_s) {
  spec.Validate(period_s);
  auto e = std::make_shared<Excitation>();
  e->spec = spec;
  e->period_s = period_s;
  e->start = std::llround(spec.start_s / period_s);
  const auto n = static_cast<std::size_t>(std::llround(spec.duration_s / period_s));
  e->v.assign(n, 0.0);
  const double a = spec.amplitude_v, f0 = spec.f0_hz, f1 = spec.f1_hz, T = spec.duration_s;
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  switch (spec.kind) {
    case ExcitationKind::kChirp: {
      const double rate = std::log(f1 / f0) / T;  // ln(f1/f0) per second
      for (std::size_t i = 0; i < n; ++i) {
        const double t = static_cast<double>(i) * period_s;
        e->v[i] = a * std::sin(kTwoPi * f0 / rate * std::expm1(rate * t));
      }
      break;
    }
    case ExcitationKind::kPrbs: {
      const auto hold = static_cast<std::size_t>(
          std::max(1.0, std::round(1.0 / (kPrbsClockPerF1 * f1 * period_s))));
      std::uint64_t state = spec.seed;
      double level = a;
      for (std::size_t i = 0; i < n; ++i) {
        if (i % hold == 0) level = (SplitMix64(state) >> 63) != 0 ? a : -a;
        e->v[i] = level;
      }
      break;
    }
    case ExcitationKind::kMultisine: {
      // whole numbers of cycles over T, log-spaced through the band, each once
      std::vector<double> lines;
      const double lo = std::max(1.0, std::ceil(f0 * T)), hi = std::floor(f1 * T);
      for (int j = 0; j < kMaxLines; ++j) {
        const double frac = kMaxLines == 1 ? 0.0 : static_cast<double>(j) / (kMaxLines - 1);
        const double cycles = std::round(lo * std::pow(hi / lo, frac));
        if (cycles >= lo && cycles <= hi && (lines.empty() || cycles > lines.back())) {
          lines.push_back(cycles);
        }
      }
      std::uint64_t state = spec.seed;
      std::vector<double> phase;
      for (std::size_t j = 0; j < lines.size(); ++j) {
        phase.push_back(kTwoPi * static_cast<double>(SplitMix64(state) >> 11) * 0x1.0p-53);
      }
      double peak = 0.0;
      for (std::size_t i = 0; i < n; ++i) {
        const double t = static_cast<double>(i) * period_s;
        double s = 0.0;
        for (std::size_t j = 0; j < lines.size(); ++j) {
          s += std::sin(kTwoPi * lines[j] / T * t + phase[j]);
        }
        e->v[i] = s;
        peak = std::max(peak, std::abs(s));
      }
      const double scale = peak > 0.0 ? a / peak : 0.0;
      for (double& v : e->v) v *= scale;
      break;
    }
  }
  return e;
}

}  // namespace cpdip
