#pragma once
/// @file
/// trajectory.csv: a run's samples, one row per sample period.
///
/// Header (a contract: scripts read these columns by name):
/// `t,x,th1,th2,xd,th1d,th2d,u,x_meas,th1_meas,th2_meas,x_est,th1_est,th2_est,xd_est,th1d_est,th2d_est`
/// t in s (6 decimals), the state in SI and the command u in V (17 significant
/// digits, so the numbers read back exactly), then the three readings and the
/// controller's estimate.

#include <filesystem>
#include <span>
#include <string>

#include "cpdip/loop/recorder.hpp"

namespace cpdip {

/// The header line of trajectory.csv, without the newline.
std::string_view TrajectoryCsvHeader();
std::string FormatTrajectoryCsv(std::span<const Sample> samples);
/// Writes FormatTrajectoryCsv to `path`; InputError "PATH: cannot write" on failure.
void WriteTrajectoryCsv(const std::filesystem::path& path, std::span<const Sample> samples);

}  // namespace cpdip
