#pragma once
/// @file
/// The safety supervisor: a latched state machine between the controller and
/// the plant, as QUARC's watchdog (preset outputs, latched until cleared).
///
///   disarmed --Arm()--> armed --a measurement within limits--> running
///       ^                 |                                       |
///       |                 +----------- any check fails -----------+--> tripped
///       +--------------------- Clear(), only within limits ------------+
///
/// It sees what a real rig's computer sees, never the true state: the
/// controller's estimate, the command, and the plant's measurement (its
/// health flag and its time stamp). Its checks, in this order:
///   - unhealthy: the plant flags the measurement as not to be trusted;
///   - stale: the measurement is older than `stale_after_s`;
///   - non-finite: the estimate or the command is NaN or infinite;
///   - cart travel: |x̂| > cart_travel_m (from the rail's centre);
///   - angle window: |th1̂| or |th1̂ + th2̂| (the links' absolute angles from
///     upright) > angle_window_rad;
///   - rate limits: |xd̂| > cart_rate_m_per_s, |th1d̂| or |th2d̂| (the joints'
///     rates) > link_rate_rad_per_s.
/// Every command leaving it is 0 V unless it is running; a trip holds the
/// reason, the time, the offending value and the limit. Update is noexcept
/// and allocation-free.

#include <cmath>
#include <limits>
#include <string>
#include <string_view>

#include "cpdip/control/controller.hpp"

namespace cpdip {

enum class SupervisorState { kDisarmed, kArmed, kRunning, kTripped };

/// The one list of trip reasons, in their order: X(enumerator, cpdip's name,
/// the generated C's code or -1 where that controller never trips so, what
/// the generated enum says of it: PREFIX for the generated names' prefix).
/// The C++ enum and ToString are made from it here, the generated C's enum
/// and PREFIX_trip_name in codegen/: the lists cannot part.
#define CPDIP_TRIP_REASONS(X)                                                                \
  X(kNone, "none", 0, "")                                                                    \
  X(kUnhealthy, "unhealthy", 1, "the caller said the encoders read with a fault")            \
  X(kStale, "stale", -1, "") /* no fresh measurement within stale_after_s */                 \
  X(kNonFinite, "non_finite", 2, "the estimate or the command was not finite")               \
  X(kCartTravel, "cart_travel", 3, "|x| passed the travel limit")                            \
  X(kAngleWindow, "angle_window", 4, "|th1| or |th1 + th2| passed the window")               \
  X(kCartRate, "cart_rate", 5, "|xd| passed its limit")                                      \
  X(kLinkRate, "link_rate", 6, "|th1d| or |th2d| passed its limit")                          \
  X(kOverrun, "overrun", -1, "") /* the loop missed its deadlines (the runtime trips it) */  \
  X(kOperator, "operator", 7, "PREFIX_stop") /* a stop asked for from outside */             \
  X(kSilent, "plant_silent", -1, "")         /* a network plant sent no valid measurement */ \
  X(kTracking, "tracking", 8, "a swing-up left its plan by more than the bound")

enum class TripReason {
#define CPDIP_TRIP_ENUMERATOR(e, name, c_code, c_comment) e,
  CPDIP_TRIP_REASONS(CPDIP_TRIP_ENUMERATOR)
#undef CPDIP_TRIP_ENUMERATOR
};

/// A trip reason as the list gives it (kTripReasons: in the enum's order).
struct TripReasonInfo {
  TripReason reason;
  std::string_view name;       ///< ToString's
  int c_code;                  ///< the generated C's PREFIX_TRIP_*, -1: none there
  std::string_view c_comment;  ///< its comment there ("PREFIX": the prefix)
};
inline constexpr TripReasonInfo kTripReasons[] = {
#define CPDIP_TRIP_INFO(e, name, c_code, c_comment) {TripReason::e, name, c_code, c_comment},
    CPDIP_TRIP_REASONS(CPDIP_TRIP_INFO)
#undef CPDIP_TRIP_INFO
};

std::string_view ToString(SupervisorState s);
std::string_view ToString(TripReason r);

/// The limits; +inf switches a check off. Units in the names.
struct SupervisorLimits {
  double cart_travel_m = std::numeric_limits<double>::infinity();
  double angle_window_rad = std::numeric_limits<double>::infinity();
  double cart_rate_m_per_s = std::numeric_limits<double>::infinity();
  double link_rate_rad_per_s = std::numeric_limits<double>::infinity();
  double stale_after_s = std::numeric_limits<double>::infinity();
  /// During a swing-up (a controller output with a planned state): the
  /// largest |xh_i - x_plan_i| per coordinate, m and rad, m/s and rad/s. The
  /// angle window does not apply then (the links pass through 180 deg);
  /// the cart travel and the rates do.
  State tracking_error = State::Constant(std::numeric_limits<double>::infinity());
  /// InputError unless every limit is > 0 (NaN refused).
  void Validate() const;
};

struct Trip {
  TripReason reason = TripReason::kNone;
  double t_s = 0.0;    ///< the loop's time of the trip
  double value = 0.0;  ///< what passed the limit (|x̂|, an angle, a rate, an age)
  double limit = 0.0;
  int coordinate = -1;  ///< kTracking: which of [x, th1, th2, xd, th1d, th2d]
};
/// "estimated |th1| = 31.2 deg passed the 30 deg window at 0.512 s", etc.
std::string Describe(const Trip& trip);

class Supervisor {
 public:
  explicit Supervisor(const SupervisorLimits& limits);
  const SupervisorLimits& limits() const { return limits_; }
  SupervisorState state() const { return state_; }
  bool tripped() const { return state_ == SupervisorState::kTripped; }
  const Trip& trip() const { return trip_; }

  /// A running loop's change of limits (loop/tuning.hpp, which lets them
  /// only tighten), from the next Update on.
  void SetLimits(const SupervisorLimits& limits) noexcept { limits_ = limits; }
  /// disarmed -> armed; nothing otherwise (a trip stays latched).
  void Arm() noexcept;
  /// The first failing check of a measurement and a controller output, as a
  /// trip at `now_s` (reason kNone if all pass). Changes nothing.
  Trip Check(const Measurement& m, const ControllerOutput& out, double now_s) const noexcept;
  /// One period: runs the checks, moves the state (armed -> running when all
  /// pass; armed or running -> tripped when one fails) and returns the
  /// command to write: out.u_v while running, else 0 V.
  double Update(const Measurement& m, const ControllerOutput& out, double now_s) noexcept;
  /// Trips from outside (an overrun, an operator's stop), latched as any trip.
  void TripNow(TripReason reason, double now_s, double value = 0.0, double limit = 0.0) noexcept;
  /// tripped -> disarmed, only when the given measurement and output pass
  /// every check; returns false (and stays tripped) otherwise. Clearing in
  /// another state does nothing and returns true.
  bool Clear(const Measurement& m, const ControllerOutput& out, double now_s) noexcept;

 private:
  SupervisorLimits limits_;
  SupervisorState state_ = SupervisorState::kDisarmed;
  Trip trip_;
};

// Inline: the checks run every period, inside the loop.
inline Trip Supervisor::Check(const Measurement& m, const ControllerOutput& out,
                              double now_s) const noexcept {
  const SupervisorLimits& l = limits_;
  const State& e = out.estimate;
  const auto trip = [now_s](TripReason r, double value, double limit) {
    return Trip{r, now_s, value, limit};
  };
  if (!m.healthy) return trip(TripReason::kUnhealthy, 0.0, 0.0);
  const double age = now_s - m.t_s;
  if (!(age <= l.stale_after_s)) return trip(TripReason::kStale, age, l.stale_after_s);
  if (!AllFinite(e) || !std::isfinite(out.u_v)) return trip(TripReason::kNonFinite, 0.0, 0.0);
  if (std::abs(e[0]) > l.cart_travel_m) {
    return trip(TripReason::kCartTravel, std::abs(e[0]), l.cart_travel_m);
  }
  if (out.planned) {
    // a swing: the estimate against the plan, coordinate by coordinate
    for (int i = 0; i < 6; ++i) {
      const double err = std::abs(e[i] - (*out.planned)[i]);
      if (err > l.tracking_error[i]) {
        return Trip{TripReason::kTracking, now_s, err, l.tracking_error[i], i};
      }
    }
  } else {
    for (const double angle : {e[1], e[1] + e[2]}) {
      if (std::abs(angle) > l.angle_window_rad) {
        return trip(TripReason::kAngleWindow, std::abs(angle), l.angle_window_rad);
      }
    }
  }
  if (std::abs(e[3]) > l.cart_rate_m_per_s) {
    return trip(TripReason::kCartRate, std::abs(e[3]), l.cart_rate_m_per_s);
  }
  for (const double rate : {e[4], e[5]}) {
    if (std::abs(rate) > l.link_rate_rad_per_s) {
      return trip(TripReason::kLinkRate, std::abs(rate), l.link_rate_rad_per_s);
    }
  }
  return trip(TripReason::kNone, 0.0, 0.0);
}

inline double Supervisor::Update(const Measurement& m, const ControllerOutput& out,
                                 double now_s) noexcept {
  if (state_ == SupervisorState::kTripped || state_ == SupervisorState::kDisarmed) return 0.0;
  const Trip t = Check(m, out, now_s);
  if (t.reason != TripReason::kNone) {
    trip_ = t;
    state_ = SupervisorState::kTripped;
    return 0.0;
  }
  state_ = SupervisorState::kRunning;
  return out.u_v;
}

}  // namespace cpdip
