#pragma once
/// @file
/// A test signal for identification: a chirp, a pseudo-random binary
/// sequence or a multisine over a band, added to the command while the loop
/// balances (as Fig 8's impulses are), from `start_s` for `duration_s`. Its
/// samples are made once, at the controller's period, before the loop runs:
/// in period k the loop adds v[k - start] (0 V outside), the same number in
/// a simulation and in real time (docs/identification.md).

#include <cstdint>
#include <memory>
#include <string_view>
#include <vector>

namespace cpdip {

enum class ExcitationKind {
  /// A A sin(phase(t)) sweeping exponentially from f0 to f1 over the
  /// duration: phase = 2 pi f0 T / ln(f1 / f0) (exp(t ln(f1 / f0) / T) - 1),
  /// so that each octave gets the same time.
  kChirp,
  /// +-A, a fair coin (SplitMix64 from the seed) held for whole periods of
  /// the clock 2.5 f1: its spectrum is the clock's sinc^2, flat to 2.3 dB
  /// down at f1 and reaching down to 0 Hz.
  kPrbs,
  /// Equal sines at up to 64 log-spaced frequencies of the band (each a
  /// whole number of cycles over the duration), phases drawn from the seed,
  /// scaled so that the largest sample is A.
  kMultisine,
};
/// "chirp", "prbs", "multisine"; empty when the name is none of them.
std::string_view ToString(ExcitationKind kind);

struct ExcitationSpec {
  ExcitationKind kind = ExcitationKind::kChirp;
  double amplitude_v = 0.0;  ///< its largest |v|, V (0: none)
  double f0_hz = 0.2;        ///< the band, Hz: 0 < f0 < f1 <= the Nyquist frequency
  double f1_hz = 5.0;
  double start_s = 2.0;      ///< from the run's start, s (>= 0)
  double duration_s = 20.0;  ///< > 0, and at least one cycle of f0
  std::uint64_t seed = 1;    ///< of the PRBS's coin and the multisine's phases
  /// InputError naming the key ("excitation.band_hz", ...) and what it
  /// expected, at the controller's period.
  void Validate(double period_s) const;
};

/// The signal sampled at a period.
struct Excitation {
  ExcitationSpec spec;
  double period_s = 1e-3;
  std::int64_t start = 0;  ///< the first period it is added in
  std::vector<double> v;   ///< V, one per period from `start`
  /// The signal in period k (0 V outside).
  double VoltageAt(std::int64_t k) const noexcept {
    const std::int64_t i = k - start;
    return i >= 0 && i < static_cast<std::int64_t>(v.size()) ? v[static_cast<std::size_t>(i)] : 0.0;
  }
};

/// Validates and samples. (At most 1e7 samples: 2.8 hours at 1 kHz.)
std::shared_ptr<const Excitation> MakeExcitation(const ExcitationSpec& spec, double period_s);

}  // namespace cpdip
