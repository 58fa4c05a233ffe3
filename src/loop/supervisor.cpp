#include "cpdip/loop/supervisor.hpp"

#include <fmt/format.h>

#include <array>
#include <cmath>

#include "cpdip/core/error.hpp"
#include "cpdip/core/units.hpp"

namespace cpdip {

std::string_view ToString(SupervisorState s) {
  switch (s) {
    case SupervisorState::kDisarmed:
      return "disarmed";
    case SupervisorState::kArmed:
      return "armed";
    case SupervisorState::kRunning:
      return "running";
    case SupervisorState::kTripped:
      return "tripped";
  }
  return "?";
}

std::string_view ToString(TripReason r) {
  const auto i = static_cast<std::size_t>(r);
  return i < std::size(kTripReasons) ? kTripReasons[i].name : "?";
}

std::string Describe(const Trip& t) {
  const std::string at = fmt::format("at {:.3f} s", t.t_s);
  switch (t.reason) {
    case TripReason::kNone:
      return "no trip";
    case TripReason::kUnhealthy:
      return "the plant flagged the measurement unhealthy " + at;
    case TripReason::kStale:
      return fmt::format("the measurement was {:.6f} s old, over the {:.6f} s limit, {}", t.value,
                         t.limit, at);
    case TripReason::kNonFinite:
      return "the estimate or the command was not finite " + at;
    case TripReason::kCartTravel:
      return fmt::format("estimated |x| = {:.4f} m passed the {} m travel limit {}", t.value,
                         t.limit, at);
    case TripReason::kAngleWindow:
      return fmt::format("an estimated link angle {:.2f} deg passed the {:.2f} deg window {}",
                         t.value * kDegPerRad, t.limit * kDegPerRad, at);
    case TripReason::kCartRate:
      return fmt::format("estimated |xd| = {:.4f} m/s passed the {} m/s limit {}", t.value, t.limit,
                         at);
    case TripReason::kLinkRate:
      return fmt::format("an estimated joint rate {:.4f} rad/s passed the {} rad/s limit {}",
                         t.value, t.limit, at);
    case TripReason::kOverrun:
      return fmt::format("{} consecutive overruns (limit {}) {}", t.value, t.limit, at);
    case TripReason::kOperator:
      return "stopped by the operator " + at;
    case TripReason::kSilent:
      return fmt::format("plant silent: no valid measurement for {} periods (limit {}) {}", t.value,
                         t.limit, at);
    case TripReason::kTracking: {
      static constexpr std::array<const char*, 6> kNames = {"x",  "th1",  "th2",
                                                            "xd", "th1d", "th2d"};
      static constexpr std::array<const char*, 6> kUnits = {"m",   "rad",   "rad",
                                                            "m/s", "rad/s", "rad/s"};
      const int i = t.coordinate >= 0 && t.coordinate < 6 ? t.coordinate : 0;
      return fmt::format(
          "during the swing-up the estimated {} left the plan by {:.4f} {}, over the {} {} bound "
          "{}",
          kNames[i], t.value, kUnits[i], t.limit, kUnits[i], at);
    }
  }
  return "?";
}

void SupervisorLimits::Validate() const {
  const auto check = [](double v, const char* what, const char* unit) {
    if (!(v > 0.0)) {
      throw InputError(
          fmt::format("supervisor: {} = {} {}: expected > 0 (inf: no limit)", what, v, unit));
    }
  };
  check(cart_travel_m, "cart travel", "m");
  check(angle_window_rad, "angle window", "rad");
  check(cart_rate_m_per_s, "cart rate", "m/s");
  check(link_rate_rad_per_s, "link rate", "rad/s");
  check(stale_after_s, "stale after", "s");
  for (int i = 0; i < 6; ++i) check(tracking_error[i], "tracking error bound", "(SI)");
}

Supervisor::Supervisor(const SupervisorLimits& limits) : limits_(limits) { limits_.Validate(); }

void Supervisor::Arm() noexcept {
  if (state_ == SupervisorState::kDisarmed) state_ = SupervisorState::kArmed;
}

void Supervisor::TripNow(TripReason reason, double now_s, double value, double limit) noexcept {
  if (state_ == SupervisorState::kTripped) return;  // the first reason stays
  trip_ = Trip{reason, now_s, value, limit};
  state_ = SupervisorState::kTripped;
}

bool Supervisor::Clear(const Measurement& m, const ControllerOutput& out, double now_s) noexcept {
  if (state_ != SupervisorState::kTripped) return true;
  if (Check(m, out, now_s).reason != TripReason::kNone) return false;
  state_ = SupervisorState::kDisarmed;
  trip_ = Trip{};
  return true;
}

}  // namespace cpdip
