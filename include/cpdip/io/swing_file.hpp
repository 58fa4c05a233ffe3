#pragma once
/// @file
/// Swing records as CSV files: a header naming the columns, then one sample
/// per line. The columns `t` (s) and `theta` are read, in any order, others
/// are ignored; blank lines and lines starting with `#` are skipped. theta is
/// in radians, degrees or raw encoder counts (`SwingCsvOptions`), measured
/// from hanging straight down.

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "cpdip/ident/pendulum_fit.hpp"

namespace cpdip {

enum class AngleUnit { kRad, kDeg, kCounts };

/// "rad", "deg" or "counts"; InputError naming `what` otherwise.
AngleUnit ParseAngleUnit(std::string_view text, std::string_view what);
std::string_view AngleUnitName(AngleUnit unit);

/// Radians per unit of `unit` (counts: 2 pi / counts_per_rev; InputError
/// unless counts_per_rev > 0).
double AngleToRadians(AngleUnit unit, std::int64_t counts_per_rev = 0);

struct SwingCsvOptions {
  AngleUnit unit = AngleUnit::kRad;
  std::int64_t counts_per_rev = 0;  ///< decoded counts per revolution, for kCounts (> 0)
  double offset_rad = 0.0;          ///< added to every angle after conversion
  /// The largest allowed deviation of a sampling step from the record's
  /// mean step, as a fraction of it: the fit assumes uniform sampling.
  double max_step_deviation = 0.01;
  /// how the front calling names the options in messages (Python: "units", ...)
  std::string units_name = "--units", counts_per_rev_name = "--counts-per-rev",
              offset_name = "--offset";
};

/// The largest distance, in sample periods, of a time stamp from the
/// least-squares uniform grid through all of them (clock drift).
inline constexpr double kMaxGridOffset = 0.25;

/// Parses a swing record. Refuses, with "SOURCE:LINE: ..." (InputError):
/// missing `t` or `theta` columns, non-numeric or non-finite values, a row
/// with too few fields, time that does not increase, angles beyond 2 pi from
/// hanging or jumping by more than pi, sampling steps beyond
/// `max_step_deviation`, time stamps drifting more than kMaxGridOffset
/// periods off a uniform grid, and (CheckSwingRecord, naming the sample)
/// records too short or too long to fit or that never swing through hanging.
SwingRecord ParseSwingCsv(std::string_view text, std::string_view source,
                          const SwingCsvOptions& options = {});
SwingRecord LoadSwingCsv(const std::filesystem::path& path, const SwingCsvOptions& options = {});

/// The record as CSV with header `t,theta` in `unit` (counts: whole numbers,
/// rounded to the nearest count).
std::string FormatSwingCsv(const SwingRecord& record, AngleUnit unit = AngleUnit::kRad,
                           std::int64_t counts_per_rev = 0);

/// The record beside a fitted model as CSV, header `t,theta,theta_fit,residual`
/// (s, rad, rad, rad; residual = theta - theta_fit), one line per sample:
/// `model[i]` is the fit's angle at sample i (FittedSwing). InputError when
/// `model` and the record differ in length.
std::string FormatFitCsv(const SwingRecord& record, const std::vector<double>& model);

/// Writes FormatFitCsv to `path`; InputError "PATH: cannot write" on failure.
void WriteFitCsv(const std::filesystem::path& path, const SwingRecord& record,
                 const std::vector<double>& model);

}  // namespace cpdip
