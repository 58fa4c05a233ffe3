#pragma once
// The drive study of `cpdip study drive` (and cpdip.study_drive), also
// summarised by `cpdip reproduce`: docs/simulation.md.

#include <nlohmann/json.hpp>

#include <string>

#include "cpdip/model/rig.hpp"

namespace cpdip::docs {

/// {"rows": [{"speed_per_volt", "bandwidth_hz", "force_limit_n", "eq31_stable",
/// "fig3_first_movement", "fig3_as_printed", "fig3_caught", "fig6_ranges",
/// "all_hold"}], "holding", "chosen" (null if none), "distance_measure",
/// "measured"} over the grid of speed-mode drives on `rig`.
nlohmann::json DriveStudy(const Rig& rig);
/// Two lines for a report: how many drives make each observation hold, and
/// the chosen one (or that none does).
std::string DriveStudySummary(const nlohmann::json& study);

}  // namespace cpdip::docs

namespace cpdip::docs {

/// The comparison of `cpdip study estimator` (issue 29, docs/estimation.md):
/// eq 32's filters, the Kalman filter and the EKF on Figs 6-8, fig7-literal
/// (erratum 11) and Fig 7 with 1x, 3x and 10x its noise's standard deviation (each Kalman filter
/// designed for the noise it meets), and the basin along Fig 3's ray.
/// {"estimators": [...], "cases": [{"case", "preset", "noise_scale",
/// "noise_variance", "results": {NAME: {"fell", "fell_at_s", "tripped",
/// "ranges": {"x_mm", "th1_deg", "th2_deg", "u_v"}, "rms_u_v"}}}],
/// "basin": {"ray", "criterion", "results": {NAME: {"radius", "upper",
/// "bounded", "runs"}}}, "fig7_rms_u_ratio": kalman / filters}.
nlohmann::json EstimatorStudy(const Rig& rig);
/// The study as a table for humans (and the report).
std::string EstimatorStudyText(const nlohmann::json& study);

}  // namespace cpdip::docs
