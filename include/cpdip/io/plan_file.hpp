#pragma once
/// @file
/// plan.csv: a swing-up plan sampled at the loop's period (`cpdip swingup plan --out`).
///
/// Header (a contract: its first eight columns are trajectory.csv's):
/// `t,x,th1,th2,xd,th1d,th2d,u`, t in s (6 decimals), the planned state in SI
/// and the planned command in V (17 significant digits, so the numbers read
/// back exactly). Row k is the plan at t = k Ts; u is held over [t, t + Ts).

#include <filesystem>
#include <string>
#include <string_view>

#include "cpdip/swingup/plan.hpp"

namespace cpdip {

std::string_view PlanCsvHeader();
std::string FormatPlanCsv(const swingup::Plan& plan);
/// Writes FormatPlanCsv to `path`; InputError "PATH: cannot write" on failure.
void WritePlanCsv(const std::filesystem::path& path, const swingup::Plan& plan);

}  // namespace cpdip
