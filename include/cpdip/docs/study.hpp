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
