#pragma once
// The drive study of `cpdip study drive` (and cpdip.study_drive), also
// summarised by `cpdip reproduce`: docs/simulation.md.

#include <nlohmann/json.hpp>

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "cpdip/model/rig.hpp"

namespace cpdip::docs {

/// A speed-mode drive's loop stiffness for a velocity loop of `bandwidth_hz`
/// on the whole moving mass M: (Kv + c) / (2 pi M) = f (docs/simulation.md),
/// at least 1e-9 N s/m; and the bandwidth of the rig's own loop.
double SpeedLoopGainFor(const Rig& rig, double bandwidth_hz);
double SpeedLoopBandwidthHz(const Rig& rig);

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

namespace cpdip::docs {

/// `cpdip study ranges` (docs/paper.md): the drive and the rail fitted to
/// the paper's printed ranges. Eq 31's gain as run on the rig, the plant's
/// drive and rail varied: force mode (N/V, lag, rail Coulomb and viscous
/// friction) and speed mode (m/s per V, the velocity loop's bandwidth, lag,
/// Coulomb friction), the dead time scanned over whole periods; each fit by
/// NLopt's Subplex (derivative-free: a range is a peak, piecewise smooth in
/// the keys) within stated bounds, the cost the squared log-ratios of the
/// simulated ranges' widths to the printed ones (Fig 6, and Fig 7 whose
/// ranges the paper calls close to Fig 6's), with Fig 8 at least as wide as
/// Fig 6 and Fig 3's first movement as printed and its links caught as
/// penalties.
struct RangeStudyOptions {
  std::vector<ActuatorModel> modes = {ActuatorModel::kForce, ActuatorModel::kSpeed};
  int max_delay_periods = 4;  ///< the scan: 0 .. this
  int evaluations = 300;      ///< per fit (a delay, a mode, a start)
  /// the widths to fit (x mm, th1 deg, th2 deg); absent: Fig 6's printed
  std::optional<std::array<double, 3>> widths;
  /// Fig 7's; absent: the same as Fig 6's (the paper: "close")
  std::optional<std::array<double, 3>> fig7_widths;
  bool with_fig3 = true;  ///< Fig 3's penalties (a test of the fit alone leaves them out)
  bool with_fig8 = true;
};
/// {"printed": {"x_mm", "th1_deg", "th2_deg"}, "widths", "fig7_widths", "fits": [{"mode",
/// "delay_s", "keys": {KEY: value}, "cost", "terms", "widths": {"fig6",
/// "fig7", "fig8"}, "ranges": {...}, "fig3": {"first_movement",
/// "as_printed", "caught"}, "fell", "evaluations"}], "best": {MODE: fit},
/// "near_best": {MODE: {"fits", KEY: {"range": [lo, hi], "bounds", "unit"}}}
/// (over the fits within 0.25 of the mode's best cost), "offset": {"x_centre_mm",
/// "steady_command_v", "note"}, "method"}
nlohmann::json RangeStudy(const Rig& rig, const RangeStudyOptions& options = {});
std::string RangeStudyText(const nlohmann::json& study);

}  // namespace cpdip::docs
