#pragma once
// Constants and rigs that several test files share.

#include <limits>
#include <numbers>

#include "cpdip/model/rig.hpp"

namespace cpdip::testing {

inline constexpr double kEps = std::numeric_limits<double>::epsilon();  ///< one ULP at 1.0
inline constexpr double kPi = std::numbers::pi;

/// The default rig with non-zero inertias and frictions, so every term of the
/// models is exercised.
inline Rig RichRig() {
  Rig rig = DefaultRig();
  rig.link1.inertia_kg_m2 = 8.2e-4;  // a 0.32 m, 0.096 kg rod: m L^2 / 12
  rig.link2.inertia_kg_m2 = 9.0e-4;  // a 0.30 m, 0.120 kg rod
  rig.cart.friction_n_s_per_m = 2.5;
  rig.link1.friction_n_m_s_per_rad = 0.01;
  rig.link2.friction_n_m_s_per_rad = 0.004;
  return rig;
}

}  // namespace cpdip::testing
