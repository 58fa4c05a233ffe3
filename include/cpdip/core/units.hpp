#pragma once
/// @file
/// Angle unit conversions. cpdip computes in SI units (radians); degrees
/// appear only at the edges (scenario files, printed tables, criteria).

#include <numbers>

namespace cpdip {

inline constexpr double kRadPerDeg = std::numbers::pi / 180.0;  ///< degrees to radians
inline constexpr double kDegPerRad = 180.0 / std::numbers::pi;  ///< radians to degrees

}  // namespace cpdip
