#pragma once
// Constants and rigs that several test files share.

#include <Eigen/Core>
#include <algorithm>
#include <cstdint>
#include <limits>
#include <numbers>
#include <random>

#include "cpdip/control/laws.hpp"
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

/// Encoder readings about a schedule's planned positions: sample k's (the
/// plan's end past its last) plus seeded normal noise of `sd` on each; the
/// same generator gives the commands' noise (Normal).
class PlanReadings {
 public:
  PlanReadings(const TrackingSchedule& s, double sd, std::uint64_t seed)
      : s_(s), gen_(seed), noise_(0.0, sd) {}
  Eigen::Vector3d operator()(int k) {
    const auto j = static_cast<std::size_t>(std::min(k, s_.samples()));
    const Eigen::Matrix<double, 6, 1>& x = s_.x[j];
    return Eigen::Vector3d(x[0] + Normal(), x[1] + Normal(), x[2] + Normal());
  }
  double Normal() { return noise_(gen_); }

 private:
  const TrackingSchedule& s_;
  std::mt19937_64 gen_;
  std::normal_distribution<double> noise_;
};

}  // namespace cpdip::testing
