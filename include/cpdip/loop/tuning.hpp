#pragma once
/// @file
/// Tuning a running loop (docs/tuning.md): a stated set of parameters, each
/// with its unit and range, that a run may change while it runs; each change
/// checked before it takes effect (finite, in range, limits only tightened,
/// and the sampled closed loop it would make on the run's rig stable with
/// stated floors of gain and phase margin, control/loop_analysis.hpp), handed
/// to the loop whole through a lock-free triple buffer (TuningInbox), taken at
/// a period boundary with a bumpless transfer and a reference ramp
/// (LoopTuning), and undone when the loop trips soon after it.
///
/// Three parts, by thread:
///   - TuningModel: the check and the set it makes (any thread; allocates,
///     may design a gain or a Kalman filter);
///   - TuningInbox: one producer (the tuner, runtime/tuner.hpp), one
///     consumer (the loop): never blocks, never allocates;
///   - LoopTuning: the loop's side, noexcept and allocation-free (the
///     runtime's RunLoop and the simulator's Run both call it, so that a
///     simulation given the same change at the same period reproduces a
///     run's commands bit for bit).

#include <Eigen/Core>
#include <array>
#include <atomic>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "cpdip/control/controller.hpp"
#include "cpdip/control/loop_analysis.hpp"
#include "cpdip/loop/supervisor.hpp"
#include "cpdip/model/rig.hpp"

namespace cpdip {

/// Who proposed a change (a log record's `source`).
enum class TuningSource : std::uint8_t {
  kCommandLine = 0,  ///< `cpdip param set`
  kPage = 1,         ///< the live page's panel
  kFoxglove = 2,     ///< a Foxglove WebSocket client's setParameters
  kPython = 3,       ///< a Python handle's set()
  kScenario = 4,     ///< a simulation's scheduled change (`simulate --param-at`)
};
/// What became of it.
enum class TuningVerdict : std::uint8_t {
  kAccepted = 1,  ///< checked and handed to the loop
  kRefused = 2,   ///< checked and refused: nothing applied
  kApplied = 3,   ///< the loop took it at this period
  kReverted =
      4,  ///< the loop tripped within revert_within_s of it: the next arm runs the last good set
};
enum class TuningReason : std::uint16_t {
  kNone = 0,
  kUnknownName = 1,    ///< no such parameter
  kMalformed = 2,      ///< the wrong type or count of values
  kNonFinite = 3,      ///< NaN or infinite
  kOutOfRange = 4,     ///< outside the parameter's range
  kLoosened = 5,       ///< a supervisor's limit may only be tightened while running
  kOffRail = 6,        ///< a reference beyond the cart's share of the rail
  kNotStationary = 7,  ///< a reference with a rate: not an equilibrium
  kUnstable = 8,       ///< the sampled closed loop's largest |z| is 1 or more
  kGainMargin = 9,     ///< a gain margin below the floor
  kPhaseMargin = 10,   ///< the phase margin below the floor
  kNotTunable = 11,    ///< not in this run (a swing-up; the noise without a Kalman filter)
  kNoToken = 12,       ///< a set without the run's token
  kWrongToken = 13,    ///< a set with another token
  kDesignFailed = 14,  ///< Q and R gave no gain (the Riccati equation failed)
  kWithAnother = 15,   ///< refused with another parameter of the same set
  kTrip = 16,          ///< (kReverted) the trip that undid it
  kNoControl = 17,     ///< the run offers no tuning (a simulation's live view)
};
std::string_view ToString(TuningSource s);
std::string_view ToString(TuningVerdict v);
std::string_view ToString(TuningReason r);

/// One tunable parameter: its name (the Foxglove parameter's, under
/// /cpdip/), unit, the count of numbers, whether it is a boolean, what it
/// means and its range in words (docs/tuning.md prints this table).
struct TunableParameter {
  std::string_view name, unit;
  int size = 1;
  bool boolean = false;
  std::string_view meaning, range;
};
/// The parameters in their fixed order (a log record's `parameter` is the
/// index; new ones are added at the end).
std::span<const TunableParameter> TunableParameters();
/// The index of `name`, or -1.
int FindTunableParameter(std::string_view name);
inline constexpr int kTunableCount = 13;

/// The floors and rates of a scenario's [tuning].
struct TuningSettings {
  /// the gain margin's floor, as a factor both ways: an upper margin of at
  /// least this and a lower one of at most its inverse (1.5: 3.5 dB). The
  /// paper's own loop (eq 31 with eq 32's filters on the built-in rig)
  /// keeps 5.35 up, 1/0.461 = 2.17 down and 11.6 deg of phase: the
  /// defaults accept it, with little phase to spare.
  double min_gain_margin = 1.5;
  double min_phase_margin_deg = 10.0;  ///< the phase margin's floor
  double revert_within_s = 2.0;        ///< a trip this soon after a change undoes it
  /// a new reference is reached along a straight ramp at these speeds
  double reference_speed_m_per_s = 0.1, reference_rate_rad_per_s = 0.1;
  /// the bumpless transfer: after a change the command moves by at most
  /// this rate from the last one until it meets the new law's, V/s
  double transfer_v_per_s = 200.0;
  /// How a gain is designed from Q and R: the discrete LQR at the run's
  /// period on this model, with the drive folded in or not (the
  /// convention of [controller]'s model and actuator; the default is the
  /// paper's, eq 31's: "el", 1 V = 1 N), and the weights the run's own gain
  /// came from, when it was designed (what a get reports, and what a set of
  /// R alone or Q alone completes).
  std::string design_model = "el";
  std::optional<ActuatorModel> design_drive;
  std::optional<Eigen::Matrix<double, 6, 1>> q;
  std::optional<double> r;
  /// InputError naming the [tuning] key unless each is finite and > 0
  /// (the gain margin's floor >= 1).
  void Validate() const;
};

/// The values a running loop holds, all at once (never half of a gain).
/// Plain fixed-size data: copied whole through the hand-over.
struct TunedSet {
  Gain K = Gain::Zero();
  State x_ref = State::Zero();
  /// the weights the gain was designed with (NaN: the gain given, or the
  /// scenario's own design)
  Eigen::Matrix<double, 6, 1> Q_diag =
      Eigen::Matrix<double, 6, 1>::Constant(std::numeric_limits<double>::quiet_NaN());
  double R = std::numeric_limits<double>::quiet_NaN();
  bool test_signal_enabled = false;
  double test_amplitude_v = 0.0;
  double slew_v_per_s = std::numeric_limits<double>::infinity();  ///< +inf: none
  SupervisorLimits limits;
  /// the Kalman filter's noise (a run with estimator = "kalman"; else NaN)
  Eigen::Matrix<double, 6, 1> process_noise =
      Eigen::Matrix<double, 6, 1>::Constant(std::numeric_limits<double>::quiet_NaN());
  Eigen::Vector3d measurement_noise =
      Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  /// the steady-state Kalman filter's constants for the noise above (with
  /// estimator = "kalman"); the law is folded in by Controller::Retune
  KalmanConstants kalman;
  bool has_kalman = false;
  std::uint32_t request = 0;  ///< the proposal that made it (0: the run's start)
  TuningSource source = TuningSource::kScenario;  ///< who proposed it
  std::uint32_t changed = 0;                      ///< bit i: TunableParameters()[i] changed by it

  /// The numbers of parameter `index` (its size; a boolean 0 or 1; a limit
  /// of none, +inf, as 0).
  void Numbers(int index, double* out) const noexcept;
  /// The controller's part.
  LawTuning Law(double transfer_step_v) const noexcept;
};

/// One name = value of a proposal, as the fronts parse it.
struct ParameterAssignment {
  std::string name;
  std::vector<double> numbers;
  bool boolean = false;  ///< given as true or false (numbers holds 1 or 0)
};
/// "NAME=VALUE" with VALUE a number, true or false, or numbers separated by
/// commas, in brackets or not ("/cpdip/controller/x_ref=[0.1,0,0,0,0,0]");
/// the /cpdip/ prefix may be left out. InputError naming the text otherwise.
ParameterAssignment ParseAssignment(std::string_view text);

/// The verdict on a proposal: all of it, or none.
struct TuningOutcome {
  bool accepted = false;
  TuningReason reason = TuningReason::kNone;
  int parameter = -1;   ///< the one refused (-1: none, or an unknown name)
  std::string name;     ///< its name as given
  double value = 0.0;   ///< the figure the reason is about (a margin, a radius, a value)
  double limit = 0.0;   ///< its floor or bound
  std::string message;  ///< "NAME: why (figure against floor)"
  TunedSet set;         ///< accepted: the new set
  /// the loop's analysis when a gain or an estimator changed
  std::optional<SampledLoopAnalysis> loop;
  double design_ms = 0.0;  ///< time spent designing (Q, R or the noise)
};

/// What a change is checked against: the run's rig (the controller's), its
/// period, estimator and drive (lag, dead time), the rail, the floors.
class TuningModel {
 public:
  /// `controller`: the run's (EffectiveControllerParams); `limits`: its
  /// supervisor's; `rail_m`: the cart's half-travel on the rail; the
  /// drive's lag (s) and dead time (whole periods) as the plant has them.
  /// InputError for invalid settings.
  TuningModel(const Rig& rig, const ControllerParams& controller, const SupervisorLimits& limits,
              double rail_m, double drive_lag_s, int drive_delay_periods,
              const TuningSettings& settings);
  /// The set in force at the start.
  const TunedSet& initial() const { return initial_; }
  const TuningSettings& settings() const { return settings_; }
  double period_s() const { return controller_.period_s; }
  /// Whether this run can be tuned at all (not a swing-up), and why not.
  bool tunable() const { return tunable_; }
  /// `changes` applied to `in_force`, checked; never throws on content.
  TuningOutcome Check(const TunedSet& in_force, std::span<const ParameterAssignment> changes) const;
  /// The loop of `set`'s gain and estimator on the run's rig.
  SampledLoopAnalysis Analyse(const TunedSet& set) const;

 private:
  Rig rig_;
  ControllerParams controller_;
  double rail_m_;
  SampledDrivePlant plant_;
  TuningSettings settings_;
  TunedSet initial_;
  bool tunable_ = true;
};

/// The hand-over from the tuner to the loop: a triple buffer (one slot the
/// producer writes, one the consumer reads, one in the middle swapped by an
/// atomic exchange), so that the loop takes the newest whole set without a
/// lock, and never sees a set half written. One producer at a time.
class TuningInbox {
 public:
  TuningInbox() = default;
  TuningInbox(const TuningInbox&) = delete;
  TuningInbox& operator=(const TuningInbox&) = delete;
  /// The producer: `s` becomes the newest (an unread older one is replaced).
  void Publish(const TunedSet& s) noexcept;
  /// The consumer: the newest set not yet taken, or null. The pointer stays
  /// valid until the next Take.
  const TunedSet* Take() noexcept;
  /// Whether a set waits (either thread).
  bool pending() const noexcept { return (middle_.load(std::memory_order_acquire) & kFresh) != 0; }

 private:
  static constexpr unsigned kFresh = 4, kIndex = 3;
  std::array<TunedSet, 3> slots_{};
  unsigned back_ = 0, front_ = 1;  // the producer's and the consumer's own
  std::atomic<unsigned> middle_{2};
};

/// The loop's side: the set in force, the last good one, the reference
/// ramp, the bumpless transfer, the undo. Noexcept, allocation-free.
class LoopTuning {
 public:
  LoopTuning(const TunedSet& initial, const TuningSettings& settings, double period_s) noexcept;
  /// `next` takes effect in period k (before its Step): the controller and
  /// the supervisor retuned, the reference ramped from where it is.
  void Apply(const TunedSet& next, std::int64_t k, Controller& controller,
             Supervisor& supervisor) noexcept;
  /// Before each Step: the ramp's reference of period k; a set that has
  /// run revert_within_s without a trip becomes the last good one.
  void BeginPeriod(std::int64_t k, Controller& controller) noexcept {
    // (one comparison a period: the next period anything is due in)
    if (k >= next_due_) [[unlikely]]
      Due(k, controller);
  }
  /// A trip in period k: the request blamed (one taken within
  /// revert_within_s; 0: none). Either way the next arm runs good().
  std::uint32_t Tripped(std::int64_t k) noexcept;
  /// Re-arming after a trip, in period k: good() back in force at once (its
  /// reference too, no ramp) in the controller and the supervisor.
  void Rearm(std::int64_t k, Controller& controller, Supervisor& supervisor) noexcept;
  const TunedSet& in_force() const noexcept { return in_force_; }
  const TunedSet& good() const noexcept { return good_; }
  bool ramping() const noexcept { return ramping_; }

 private:
  void Ramp(std::int64_t k, Controller& controller) noexcept;
  void Due(std::int64_t k, Controller& controller) noexcept;
  void Schedule() noexcept;
  TunedSet in_force_, good_;
  std::int64_t next_due_ = std::numeric_limits<std::int64_t>::max();
  double period_s_, transfer_step_v_;
  double speed_m_per_s_, rate_rad_per_s_;
  std::int64_t settle_periods_;
  std::int64_t changed_at_ = 0;
  bool settled_ = true, ramping_ = false;
  State ramp_from_ = State::Zero(), ramp_to_ = State::Zero();
  std::int64_t ramp_start_ = 0, ramp_periods_ = 1;
};

/// A simulation's scheduled change: `set` proposed in period `period`.
struct ScheduledTuning {
  std::int64_t period = 0;
  std::vector<ParameterAssignment> set;
};

}  // namespace cpdip
