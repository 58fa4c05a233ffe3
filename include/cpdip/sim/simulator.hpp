#pragma once
/// @file
/// The sampled-data simulation of the rig: the loop of loop/period.hpp over a
/// simulated clock, a SimulatedPlant, the Controller, the Supervisor and a
/// Recorder. Every period k (docs/simulation.md gives the order in full):
///
///   fall check on the true state x(t_k)        (the simulator's own verdict)
///   y_k   = encoders(x(t_k)) + noise_k          SimulatedPlant::Read
///   u_k   = Controller::Step(y_k)               eq 32 filters, u = -K (xh - x_ref), +-10 V
///   u_k   = Supervisor::Update(...)             0 V once tripped
///   SimulatedPlant::Write(u_k), record, SimulatedPlant::Advance(Ts)
///
/// With `ideal`, the loop is exact full-state feedback: xh_k = x(t_k), no
/// saturation, no disturbance, the command taken as the force (for checking
/// against other tools).
///
/// A run ends early, with `fell` and the time, when |th1| or the top link's
/// absolute angle |th1 + th2| passes the angle limit, the cart leaves the rail,
/// or the state stops being finite; nothing after that is recorded. The
/// supervisor's trips (from the estimate, never the true state) are reported
/// beside: a tripped run goes on with 0 V until it falls or ends.

#include <Eigen/Core>
#include <atomic>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "cpdip/control/controller.hpp"
#include "cpdip/control/schedule_source.hpp"
#include "cpdip/core/types.hpp"
#include "cpdip/loop/recorder.hpp"
#include "cpdip/loop/supervisor.hpp"
#include "cpdip/loop/tuning.hpp"
#include "cpdip/model/rig.hpp"
#include "cpdip/plant/simulated_plant.hpp"

namespace cpdip {

/// The supervisor's limits in a simulation; an absent limit takes the
/// simulator's default, loose enough to trip no run before its fall: cart
/// travel 2 x the rail limit, angle window max(90 deg, 2 x the fall angle),
/// no rate limits, staleness 10 periods (a simulated measurement is never
/// late).
struct SupervisorConfig {
  std::optional<double> cart_travel_m, angle_window_rad, cart_rate_m_per_s, link_rate_rad_per_s,
      stale_after_s;
  std::optional<State> tracking_error;  ///< during a swing-up; absent: none
};

/// The controller of a simulation: the law, its period and limits. The rig
/// gives the eq 32 filters, the voltage limit and the encoder resolutions
/// (its [filters], [actuator] max_voltage, [encoders]) unless set here, so a
/// configuration has one source for each (EffectiveControllerParams).
struct ControllerSettings {
  Gain K = Gain::Zero();                                              ///< u = -K (xh - x_ref)
  State x_ref = State::Zero();                                        ///< the state to hold
  double period_s = 1e-3;                                             ///< Ts
  double max_slew_v_per_s = std::numeric_limits<double>::infinity();  ///< inf: none
  TestSignal test_signal;  ///< added to the command before its limit (Fig 8)
  std::optional<double> cart_cutoff_hz, link_cutoff_hz, damping;  ///< absent: the rig's
  std::optional<double> max_voltage_v;                            ///< absent: the rig's
  /// a swing-up's schedule, tracked from t = 0, then the law above (the
  /// catch); null: the law above throughout
  std::shared_ptr<const TrackingSchedule> tracking;
  /// with a schedule: the early catch's box about x_ref (ControllerParams::
  /// catch_region; swingup/catch.hpp finds one); zero: the catch at its end
  State catch_region = State::Zero();
  /// the estimator (docs/estimation.md): eq 32's filters (the paper's), the
  /// steady-state Kalman filter of the sampled upright model, or the EKF
  EstimatorKind estimator = EstimatorKind::kFilters;
  /// the Kalman filter's W (6) and V (3) diagonals; absent: DefaultProcessNoise
  /// at the period, and DefaultMeasurementNoise with the run's noise variance
  std::optional<Eigen::Matrix<double, 6, 1>> process_noise;
  std::optional<Eigen::Vector3d> measurement_noise;
  /// The rig the controller is built for (its filters, voltage limit,
  /// encoders, and the model-based estimators' design); absent: the plant's.
  /// A study of a plant that departs from the design (Monte Carlo, the
  /// robustness sweep) keeps the nominal rig here: the controller does not
  /// know the rig it runs on.
  std::optional<Rig> model_rig;
};

struct SimulationConfig;

/// A swing-up replanned while it runs (docs/swingup.md): every
/// `interval_s` the source plans from the estimate of that period k, and
/// the schedule takes effect in period k + latency / Ts, the planner's time
/// modelled so (a real-time run switches in the same period, or not at all
/// when its plan is late). Both whole numbers of periods; latency at least
/// one period and at most the interval.
struct Replanning {
  double interval_s = 0.5;
  double latency_s = 0.1;
  /// makes each run's source (its own warm start) from the run's
  /// configuration, once per run
  std::function<std::unique_ptr<ScheduleSource>(const SimulationConfig&)> make;
  /// interval and latency in periods of `period_s` (InputError unless whole
  /// numbers of periods, 1 <= latency <= interval)
  std::pair<std::int64_t, std::int64_t> InPeriods(double period_s) const;
};

/// A logged run's overrun: `periods` periods passed over after period `after`.
struct PassedOver {
  std::int64_t after = 0;
  std::int64_t periods = 0;
};

struct SimulationConfig {
  Rig rig = DefaultRig();  ///< the plant's physics, sensors and drive
  ControllerSettings controller;
  State x0 = State::Zero();
  double duration_s = 10.0;
  int substeps = 4;  ///< RK4 steps per period
  bool ideal = false;
  PlantForm plant = PlantForm::kEulerLagrange;
  Integrator integrator = Integrator::kRk4;
  Eigen::Vector3d noise_variance = Eigen::Vector3d::Zero();  ///< m^2, rad^2, rad^2
  ForcePulse force_pulse;                                    ///< on the cart
  double computation_delay_s = 0.0;  ///< the command takes effect this long into its period
  /// the drive's transport delay: a command takes effect this much later, a
  /// whole number of periods (0 V before the first arrives); at most 0.1 s
  double drive_delay_s = 0.0;
  /// white noise on the command at the drive, its standard deviation, V
  double command_noise_v = 0.0;
  SupervisorConfig supervisor;
  std::uint64_t seed = 1;
  double angle_limit_rad = 0.5235987755982988;  ///< 30 deg: the fall verdict
  /// |x| beyond this: off the rail; absent: the rig's rail.half_travel
  std::optional<double> rail_limit_m;
  bool record = true;  ///< keep every sample
  /// a swing-up replanned as it runs; absent: its one schedule throughout
  std::optional<Replanning> replanning;
  /// a running loop's tuning (docs/tuning.md): the floors and rates of a
  /// scenario's [tuning]
  TuningSettings tuning;
  /// changes proposed in given periods (`simulate --param-at`), each
  /// checked as a running loop's is (TuningModelFor; a refused one is an
  /// InputError) and taken before that period's Step, as RunLoop takes one
  std::vector<ScheduledTuning> tuning_changes;
  /// periods the loop passed over (`simulate --skip-at`), as a logged run's
  /// overruns: after period `after`'s Step the rig moves on `periods` more
  /// periods under the command held and the controller is told
  /// (Controller::Skip), as RunLoop does; the next sample is at after +
  /// periods + 1. Strictly increasing `after`, `periods` >= 1.
  std::vector<PassedOver> passed_over;
};

/// What each part of the loop is built from.
ControllerParams EffectiveControllerParams(const SimulationConfig& config);
SimulatedPlantParams EffectivePlantParams(const SimulationConfig& config);
/// The drive delay in whole periods (0 in the ideal loop).
int DriveDelayPeriods(const SimulationConfig& config);
SupervisorLimits EffectiveSupervisorLimits(const SimulationConfig& config);
/// |x| beyond this: off the rail (the scenario's limit, else the rig's half travel)
double EffectiveRailLimit(const SimulationConfig& config);

/// What a change to this run is checked against (loop/tuning.hpp): the
/// controller's rig (model_rig, else the plant's), `controller` (its
/// EffectiveControllerParams), the supervisor's limits, the rail, the
/// drive's lag and dead time, the scenario's [tuning].
TuningModel TuningModelFor(const SimulationConfig& config, const ControllerParams& controller,
                           const SupervisorLimits& limits);
/// The scheduled changes checked in order, each on the set the one before
/// made: (period, set), request numbers 1, 2, ...; InputError naming the
/// change, its period and the reason for the first refused.
std::vector<std::pair<std::int64_t, TunedSet>> CheckedTuning(const SimulationConfig& config,
                                                             const ControllerParams& controller);

/// Throws InputError naming what is wrong; Simulate and SimulateBatch call it.
void ValidateSimulation(const SimulationConfig& config);

/// The simulator's fall verdict on a true state x (its own, from the state
/// itself; the supervisor's trips come from the estimate): why a run ends at
/// x, or empty while it goes on. In this order: the plant left the
/// Brayton-Moser domain (`left_domain`), x is not finite, |th1| or the top
/// link's absolute angle |th1 + th2| passed config.angle_limit_rad (not while
/// `swinging` up along a plan: the links pass through pi), |x| left the rail
/// (EffectiveRailLimit). Simulate, SimulateBatch and the Python environment
/// (cpdip.env) all end a run by it.
std::optional<std::string> FallVerdict(const SimulationConfig& config, const State& x,
                                       bool left_domain = false, bool swinging = false);

struct SimulationResult {
  bool fell = false;
  /// SimulateBatch was stopped (BatchControl::stop) before this run started:
  /// nothing else in the result holds
  bool skipped = false;
  std::optional<double> fell_at_s;
  std::string fell_reason;
  bool tripped = false;  ///< the supervisor tripped (on the estimate)
  /// a swing-up: the largest |x - x_plan| of the true state per coordinate
  /// over the periods that tracked the plan (absent without one)
  std::optional<State> tracking_error_max;
  /// with replanning: the periods a replanned schedule took effect in, and
  /// how many plans were asked for (a plan may be refused or infeasible)
  std::vector<std::int64_t> schedule_switches;
  /// a swing-up: the period after which the stationary law holds (the
  /// first whose Step ended caught: the plan's end, or the early catch)
  std::optional<double> caught_at_s;
  int replans = 0;
  /// periods passed over as SimulationConfig::passed_over asked
  std::int64_t skipped_periods = 0;
  std::optional<double> trip_at_s;
  std::string trip_reason;  ///< ToString(TripReason), e.g. "angle_window"
  std::string trip_detail;  ///< Describe(trip)
  SimulationSummary summary;
  /// the true state at the last sample taken: t = duration, or the fall's
  /// time for a run that fell
  State final_state = State::Zero();
  std::vector<Sample> trajectory;  ///< empty unless config.record
};

/// Validates the configuration (InputError naming what is wrong) and runs it.
SimulationResult Simulate(const SimulationConfig& config);

/// One period of a simulation as it happened, for an observer (the live view).
struct PeriodView {
  long k = 0;                 ///< the period's index
  double t = 0.0;             ///< its time, s
  State x = State::Zero();    ///< the true state at t
  double u = 0.0;             ///< the command written, V
  double u_controller = 0.0;  ///< the controller's command before the supervisor
  Eigen::Vector3d measured = Eigen::Vector3d::Zero();  ///< what the sensors read
  State estimate = State::Zero();                      ///< the controller's estimate
  SupervisorState supervisor = SupervisorState::kDisarmed;
  TripReason trip = TripReason::kNone;
  bool saturated = false;
};
using PeriodObserver = std::function<void(const PeriodView&)>;

/// Simulate, calling `observer` (if set) after every period on the calling
/// thread: it may pace the run against a clock or hand the period on. The
/// result is the same as without it.
SimulationResult Simulate(const SimulationConfig& config, const PeriodObserver& observer);

/// Runs every configuration, on `threads` threads (0: all cores); results in
/// the order given. Every configuration is validated before any runs; an
/// exception in a run reaches the caller. Each run has its own generator, so
/// the results do not depend on the number of threads. Runs whose plant is
/// the Euler-Lagrange model by RK4 under a constant force per period go up to
/// SimulatedPlant::kLockstepLanes at a time through the lockstep advance, one
/// per SIMD lane (docs/simulation.md), which gives each exactly the result
/// Simulate gives it alone.
std::vector<SimulationResult> SimulateBatch(const std::vector<SimulationConfig>& configs,
                                            int threads = 0);

/// What a caller of SimulateBatch may watch and stop.
struct BatchControl {
  /// once set, runs not yet started are skipped (SimulationResult::skipped)
  const std::atomic<bool>* stop = nullptr;
  /// told the number of runs just finished, from the worker threads (so it
  /// must be thread-safe); empty: nobody is told
  std::function<void(std::size_t)> progress;
};

/// SimulateBatch, watched and stoppable.
std::vector<SimulationResult> SimulateBatch(const std::vector<SimulationConfig>& configs,
                                            int threads, const BatchControl& control);

}  // namespace cpdip
