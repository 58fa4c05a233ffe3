#pragma once
/// @file
/// A run for identification (ident/log_fit.hpp) from the files a run
/// leaves: the crash-safe log of `cpdip run --log`, its CSV (`cpdip log
/// export`) or a simulation's trajectory.csv. Only the periods the loop ran
/// in (the supervisor running): the longest stretch of them.

#include <filesystem>
#include <optional>
#include <string>

#include "cpdip/ident/log_fit.hpp"
#include "cpdip/model/rig.hpp"

namespace cpdip::docs {

struct LoadedRun {
  RunRecord run;
  /// the rig the run's controller had (the log's header); absent for a CSV
  std::optional<Rig> rig;
  std::size_t skipped = 0;  ///< periods before and after the stretch the loop ran in
};

/// InputError naming the file: unreadable, not a log, damaged (the first bad
/// byte and what is wrong there, as `cpdip log check` says), or no period
/// the loop ran in.
LoadedRun LoadRunLog(const std::filesystem::path& path);
/// The CSV of `cpdip log export` or a trajectory.csv (columns t, u, x_meas,
/// th1_meas, th2_meas, x_est .. th2d_est; `supervisor` when the file has it).
LoadedRun LoadRunCsv(const std::filesystem::path& path);

}  // namespace cpdip::docs
