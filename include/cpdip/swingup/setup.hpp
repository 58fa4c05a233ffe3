#pragma once
/// @file
/// A swing-up as the loop runs it: the plan for a rig, its tracking
/// schedule, and the simulation's configuration that starts hanging, tracks
/// the plan and catches (`--preset swingup`, docs/swingup.md).

#include <limits>
#include <optional>
#include <string_view>

#include "cpdip/core/types.hpp"
#include "cpdip/sim/simulator.hpp"
#include "cpdip/swingup/plan.hpp"
#include "cpdip/swingup/tracking.hpp"

namespace cpdip::swingup {

/// What a swing-up is made of; every field has the default the preset uses.
struct SwingupSpec {
  /// the plan's T, s: with R and the bound below, 5 s catches 197 to 200 of
  /// the new user's 200 Monte Carlo draws on the built-in rig, 4 s at most
  /// 69% at any R (docs/swingup.md)
  double duration_s = 5.0;
  bool min_time = false;  ///< the shortest T instead
  int intervals = 150;    ///< collocation intervals
  double max_link_rate_rad_s = kTrackableLinkRate;
  double max_cart_speed_m_s = std::numeric_limits<double>::infinity();
  double rail_margin_m = 0.1;
  /// the plan's command stays within this fraction of the rig's
  /// max_voltage, the rest left to the feedback: a plan at the limit
  /// leaves none, and 5% off in the masses then fails 3 swings in 4
  /// (docs/swingup.md)
  double voltage_headroom = 0.8;
  /// the tracking's Q diagonal (absent: the paper's) and R, per V^2;
  /// absent: kForceWeight per (N/V)^2 of the drive at rest (DefaultR), the
  /// same weight on the force whatever the drive's gain: 0.2 on the
  /// built-in 1 N/V drive, 0.8 on rigs/swingup.toml's 2 N/V (the paper's
  /// 0.01 gives gains of 165 V/rad on th1, which outrun eq 32's filters)
  std::optional<Vector6> q;
  std::optional<double> r;
  static constexpr double kForceWeight = 0.2;  ///< R per V^2 at 1 N/V
  /// the rates on the tracking error (true) or eq 32's filters on the readings
  bool filter_tracking_error = true;
  double settle_s = 5.0;  ///< the run goes on this long after the plan's end
  /// the supervisor's bound on |xh - x_plan| during the swing, per
  /// coordinate (m, rad, rad, m/s, rad/s, rad/s): ten times and more what
  /// the full chain with Fig 7's noise shows
  /// (0.025 m, 0.02 rad, 0.6 rad/s); the cart's 0.3 m: a rig 5% off drifts
  /// from the planned x by more than 0.15 m and recovers (docs/swingup.md)
  State tracking_bound = (State() << 0.3, 0.5, 0.5, 1.5, 6.0, 6.0).finished();

  /// Replanning while the swing runs (docs/swingup.md): every
  /// replan_interval_s from the estimate (0: never), taking effect
  /// replan_latency_s later, over the horizon's policy: kRemaining, to the
  /// first plan's end (no replan with less than min_horizon_s left). (A
  /// receding horizon waits for the early catch: its plan's end, where the
  /// catch now comes, would never arrive.)
  enum class Horizon { kRemaining };
  double replan_interval_s = 0.0;
  double replan_latency_s = 0.1;
  Horizon horizon = Horizon::kRemaining;
  double min_horizon_s = 0.5;
  /// The early catch (docs/swingup.md): the stationary gain from the first
  /// estimate inside the box FindCatchRegion checks it to catch from,
  /// before the plan's end; false: at the plan's end only.
  bool early_catch = false;

  PlanRequest Request(const Rig& rig) const;      ///< the plan's request for `rig`
  TrackingWeights Weights(const Rig& rig) const;  ///< Q and R (DefaultR for `rig`)
  /// kForceWeight x (the drive's force per volt at rest / 1 N/V)^2
  static double DefaultR(const Rig& rig);
};

struct SwingupBuild {
  Plan plan;
  std::shared_ptr<const TrackingSchedule> schedule;
};

/// "remaining"; nullopt for anything else.
std::optional<SwingupSpec::Horizon> ParseHorizon(std::string_view name);
std::string_view ToString(SwingupSpec::Horizon horizon);

/// Plans for `rig` and derives the schedule. Throws InputError when no plan
/// exists within the rig's limits (saying so and naming `cpdip swingup plan`).
SwingupBuild BuildSwingup(const Rig& rig, const SwingupSpec& spec);

/// Sets `config`'s schedule (and, with a replan interval, its replanning
/// from that plan, for the controller's model rig) from a build.
void UseSwingup(SimulationConfig& config, const SwingupSpec& spec, const SwingupBuild& build);

/// Makes `config` a swing-up of its rig: the schedule, the start at the
/// hanging rest, the duration T + settle, the supervisor's tracking bound;
/// the stationary gain and everything else stay (the catch is that gain).
/// Returns the plan.
Plan ApplySwingup(SimulationConfig& config, const SwingupSpec& spec);

/// Only the schedule again, for the config's rig (a scenario that changed
/// the rig or the spec after the preset); x0 and the duration stay.
void ReplanSwingup(SimulationConfig& config, const SwingupSpec& spec);

}  // namespace cpdip::swingup
