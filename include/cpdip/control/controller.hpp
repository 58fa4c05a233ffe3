#pragma once
/// @file
/// The rig's computer, once per sample period: what the DS1103 ran in the
/// paper's Section 4 (Fig 5's Simulink model), as one component that the
/// simulator and a real-time loop both call.
///
/// Each period k, with the encoder readings y_k = [x, th1, th2] (m, rad):
///
///   xh_k = [y_k, H(y)_k]                         the estimate (eq 32 filters on y;
///                                                or a Kalman filter: EstimatorKind)
///   v_k  = -K (xh_k - x_ref) + d(t_k)            d: an optional test signal (Fig 8)
///   u_k  = sat_{+-Umax}(slew(v_k, u_{k-1}))      V, held for the period
///
/// u = -K x as in MATLAB, python-control and Drake; the state order is
/// [x, th1, th2, xd, th1d, th2d] (docs/CONVENTIONS.md). With
/// `full_state`, the measurement carries the whole state and xh_k is that
/// state (the ideal loop: same law, no filters).
///
/// Constant parameters (ControllerParams, validated once) are apart from the
/// working memory (the filters' or the Kalman filter's state and the last
/// command), as in MuJoCo's mjModel/mjData: Reset() clears the memory, Step()
/// is noexcept and allocation-free, so a real-time thread may call it.
///
/// The controller is two parts and the limits: an estimator (one type per
/// kind, control/estimators.hpp: eq 32's filters on the readings or on a
/// schedule's tracking error, the steady-state Kalman filter, the EKF, the
/// Kalman filter along a plan, the filters through a swing and the Kalman
/// filter after it, the ideal loop's full state) and a law (control/laws.hpp:
/// the stationary law with its test signal, a schedule then the stationary
/// law). The parameters choose the two types once, at construction; Step
/// dispatches on them by a switch on each (StepAnyPair), each pair's period
/// compiled as one piece: no virtual call, no allocation.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string_view>
#include <type_traits>
#include <variant>

#include "cpdip/control/derivative_filter.hpp"
#include "cpdip/control/estimators.hpp"
#include "cpdip/control/laws.hpp"
#include "cpdip/control/measurement.hpp"
#include "cpdip/core/types.hpp"
#include "cpdip/model/rig.hpp"

namespace cpdip {

/// How the controller estimates the state from the three positions
/// (docs/estimation.md); each is a type of control/estimators.hpp.
enum class EstimatorKind {
  kFilters,         ///< "filters": eq 32's filtered derivatives of the readings (the paper's)
  kKalman,          ///< "kalman": the steady-state Kalman filter of the sampled upright model
  kExtendedKalman,  ///< "ekf": an extended Kalman filter on the nonlinear model
  kPlanKalman,      ///< "tvkf": the time-varying Kalman filter along a swing-up's plan
  /// "filters-kalman": eq 32's filters on the tracking error in a swing,
  /// the upright Kalman filter from the catch on
  kFiltersThenKalman,
};
std::string_view ToString(EstimatorKind kind);
/// "filters", "kalman", "ekf", "tvkf" or "filters-kalman"; nullopt for
/// anything else.
std::optional<EstimatorKind> ParseEstimatorKind(std::string_view name);

/// Everything constant about the controller. Units in the names, SI inside.
struct ControllerParams {
  Gain K = Gain::Zero();        ///< u = -K (xh - x_ref), V per SI state unit
  State x_ref = State::Zero();  ///< the state to hold
  double period_s = 1e-3;       ///< sample period Ts (the paper's 1 ms)
  FilterParams filters;         ///< eq 32: cutoffs (Hz) and damping of the rate estimators
  /// The command's limit, V (the DAC's +-10 V); +inf: none (the ideal loop).
  double max_voltage_v = 10.0;
  /// The command's largest change per second, V/s; +inf: none.
  double max_slew_v_per_s = std::numeric_limits<double>::infinity();
  /// The measurement is the full state: no filters, xh = x (the ideal loop).
  bool full_state = false;
  /// metres or radians per count of each encoder, for measurements in counts
  Eigen::Vector3d resolution = Eigen::Vector3d::Ones();
  /// counts added to a measurement in counts before scaling: where each
  /// encoder's zero lies from the convention's (EncoderParams::ZeroCounts;
  /// half a turn for a link switched on hanging), whole counts
  Eigen::Vector3d zero_counts = Eigen::Vector3d::Zero();
  TestSignal test_signal;
  /// A swing-up's schedule, tracked from the first period after Reset, then
  /// the law above; null: the law above from the start. Its rates are
  /// estimated on the tracking error: xh = [y, x_plan_d + H(y - y_plan)],
  /// eq 32's filters on a small, slow signal instead of the swing itself.
  std::shared_ptr<const TrackingSchedule> tracking;
  /// The early catch (docs/swingup.md): with a schedule, the law above from
  /// the period after the first estimate within these half-widths of x_ref
  /// (|xh_i - x_ref_i| <= h_i for all six), before the schedule's end; zero
  /// (the default): at its end only. Each finite and >= 0.
  State catch_region = State::Zero();
  /// The estimator of the rates (and, model-based, of the positions too);
  /// eq 32's `filters` unless set. A model-based one needs `estimator_model`
  /// and replaces the filters, also while a schedule is tracked.
  EstimatorKind estimator = EstimatorKind::kFilters;
  std::shared_ptr<const EstimatorModel> estimator_model;

  /// The rig's part of the controller: its [filters], [actuator] max_voltage
  /// and the encoders' resolutions; K = 0, x_ref = 0, Ts = 1 ms.
  static ControllerParams FromRig(const Rig& rig);
  /// Throws InputError naming the field, the value and what is expected:
  /// finite K and x_ref, 0 < Ts <= 1 s, max voltage and slew > 0, positive
  /// resolutions, a valid test signal, and (unless full_state) filters with
  /// 0 < fc < 0.5/Ts (Nyquist), damping > 0.
  void Validate() const;
};

/// A running loop's change to the controller (loop/tuning.hpp checks it
/// first), taken whole at a period boundary by Controller::Retune.
struct LawTuning {
  Gain K = Gain::Zero();          ///< the stationary law's gain
  State x_ref = State::Zero();    ///< its reference now (a ramp moves it by SetReference)
  double test_amplitude_v = 0.0;  ///< Fig 8's impulses (0: off)
  double slew_v_per_s = std::numeric_limits<double>::infinity();  ///< +inf: none
  /// a steady-state Kalman filter's new constants (its noise redesigned);
  /// null: its model kept. Either way the law is folded in again with K.
  const KalmanConstants* kalman = nullptr;
  /// the bumpless transfer: in the first Step after the change the new
  /// law's command is offset by the old law's minus the new one's on the
  /// same estimate (so the command does not jump), and that offset then
  /// fades by at most this much per period (and no faster than the slew
  /// limit allows); +inf: no transfer, the new law at once
  double transfer_step_v = std::numeric_limits<double>::infinity();
};

/// What one step gives: the command, the estimate it came from, and whether
/// a limit (range or slew) cut it.
struct ControllerOutput {
  double u_v = 0.0;
  State estimate = State::Zero();
  bool saturated = false;
  /// while a schedule is tracked: the planned state of this period (the
  /// supervisor checks the tracking error against it); null otherwise
  const State* planned = nullptr;
};

class Controller {
 public:
  /// Validates the parameters (InputError) and builds the parts they name.
  explicit Controller(const ControllerParams& params);
  const ControllerParams& params() const { return params_; }

  /// Clears the working memory: the filters start at rest on `first` (as if
  /// the rig had stood there forever), the last command is 0 V.
  void Reset(const Measurement& first) noexcept;
  /// One sample period: the estimate, the law, the limits.
  ControllerOutput Step(const Measurement& m) noexcept;
  /// With a schedule: whether its end has been reached (the stationary law
  /// holds from then on); false without one.
  bool caught() const noexcept {
    return std::visit([](const auto& law) { return law.caught(); }, law_);
  }
  /// The command the plant got in this period, after the supervisor (0 V
  /// while disarmed or tripped): what a model-based estimator predicts with
  /// in the next Step. Step takes its own command as applied until told
  /// otherwise; loop/period.hpp's StepPeriod and the runtime tell it.
  void Applied(double u_v) noexcept {
    std::visit([u_v](auto& e) { e.Applied(u_v); }, estimator_);
  }
  /// `periods` periods passed without a Step (a real-time loop's skipped
  /// deadlines): the schedule and the test signal move on by as many, and a
  /// model-based estimate is predicted over them (at most kMaxSkipPredicted;
  /// past that it stays where it is, and the loop's own checks judge it).
  void Skip(std::int64_t periods) noexcept;
  static constexpr std::int64_t kMaxSkipPredicted = cpdip::kMaxSkipPredicted;
  /// With a schedule not yet ended: the plan's state of the next Step's
  /// period (what a silent plant is predicted about); null otherwise.
  const State* upcoming() const noexcept {
    return std::visit([](const auto& law) { return law.upcoming(); }, law_);
  }

  /// A swing-up's schedule replaced at this period boundary (a replan,
  /// docs/swingup.md): from the next Step on, `next`, whose sample 0 is the
  /// period `origin` (counted from Reset, as period()); an estimate about
  /// the reference (eq 32's filters on the tracking error) goes on from
  /// where it was. Returns the schedule replaced, for the caller to release
  /// where freeing memory is allowed; null, and `next` kept, when refused:
  /// no schedule, caught already, or the next period outside `next`.
  /// Noexcept and allocation-free.
  std::shared_ptr<const TrackingSchedule> SwitchSchedule(
      std::shared_ptr<const TrackingSchedule>& next, std::int64_t origin) noexcept;
  /// The next Step's period, counted from Reset (0: the first Step); -1
  /// without a schedule.
  std::int64_t period() const noexcept {
    const ScheduleLaw* law = std::get_if<ScheduleLaw>(&law_);
    return law != nullptr ? law->period() : -1;
  }

  /// A running loop's change (LawTuning), whole, between two Steps: the
  /// gain, the reference, the impulses' amplitude and the slew limit from
  /// the next Step on; a steady-state Kalman filter's law refolded (and its
  /// constants replaced when given); the bumpless transfer of
  /// LawTuning::transfer_step_v (a change to the same gain and reference
  /// leaves every command as it was, bit for bit). Noexcept and
  /// allocation-free.
  void Retune(const LawTuning& t) noexcept;
  /// The stationary law's reference from the next Step on (a reference
  /// ramp's step; a Kalman filter's folded law follows it).
  void SetReference(const State& x_ref) noexcept;
  /// Whether a bumpless transfer's offset is still fading.
  bool transferring() const noexcept { return bump_active_; }

  /// The law alone: -K (xh - x_ref), before any limit (StateFeedback's
  /// order). The ideal loop and Step evaluate exactly this expression.
  static double Law(const ControllerParams& p, const State& xh) noexcept {
    return Law(p, xh[0], xh[1], xh[2], xh[3], xh[4], xh[5]);
  }
  static double Law(const ControllerParams& p, double x, double th1, double th2, double xd,
                    double th1d, double th2d) noexcept {
    return StateFeedback(p.K, p.x_ref, x, th1, th2, xd, th1d, th2d);
  }

  /// The steady-state Kalman filter's numbers for `p` (what the Controller
  /// runs, and what the generated C writes as its constants); zeros without
  /// an estimator_model.
  using Linear = KalmanConstants;
  static Linear LinearOf(const ControllerParams& p);

  /// The parts, one alternative per kind (filters-kalman: one per way of
  /// filtering the swing; the first of each the default).
  using Estimator =
      std::variant<RateFilters, ErrorRateFilters, SteadyKalman, ExtendedKalman, PlanKalman,
                   FiltersThenKalman, ReadingFiltersThenKalman, FullStateEstimator>;
  using LawPart = std::variant<StationaryLaw, ScheduleLaw>;

 private:
  // one period of a pair of parts, from the measurement and its readings y
  // (SI: Readings)
  template <class E, class L>
  ControllerOutput StepWith(E& estimator, L& law, const Measurement& m, double y0, double y1,
                            double y2) noexcept;
  ControllerOutput StepAnyPair(const Measurement& m, double y0, double y1, double y2) noexcept;
  /// a schedule's early catch after this period's estimate `e`: from the
  /// next period on the stationary law, and an estimate about the
  /// reference moved from the plan's next state to the plan's end
  template <class E, class L>
  [[gnu::always_inline]] static void CatchEarly(E& estimator, L& law, const double* e) noexcept {
    if constexpr (std::is_same_v<L, ScheduleLaw>) {
      if (law.InCatchRegion(e)) [[unlikely]] {
        const State from = *law.upcoming();
        estimator.Rebase(from, law.CatchNow());
      }
    }
  }
  /// the slew and range limits on the law's v: out.u_v, out.saturated
  void Limit(double v, ControllerOutput& out) noexcept {
    double u = v;
    if (slew_step_v_ < std::numeric_limits<double>::infinity()) {
      u = std::clamp(u, last_u_v_ - slew_step_v_, last_u_v_ + slew_step_v_);
    }
    u = std::clamp(u, -params_.max_voltage_v, params_.max_voltage_v);
    out.u_v = u;
    out.saturated = std::abs(u) >= params_.max_voltage_v || u != v;
    last_u_v_ = u;
  }
  /// the readings in SI from a measurement in counts or in SI
  void Readings(const Measurement& m, double* y) const noexcept {
    const double* res = params_.resolution.data();
    const double* zc = params_.zero_counts.data();
    y[0] = m.in_counts ? (m.positions[0] + zc[0]) * res[0] : m.positions[0];
    y[1] = m.in_counts ? (m.positions[1] + zc[1]) * res[1] : m.positions[1];
    y[2] = m.in_counts ? (m.positions[2] + zc[2]) * res[2] : m.positions[2];
  }

  const ControllerParams params_;
  // the parts (constants and working memory each) and the limits' memory
  Estimator estimator_;
  LawPart law_;
  double last_u_v_ = 0.0;
  // the slew limit's step per period (+inf: none; a tuned loop changes it)
  double slew_step_v_;
  // a retune's bumpless transfer: the old law (for the first Step's
  // offset), the offset now and how much it fades per period
  bool bump_active_ = false, bump_pending_ = false;
  double bump_v_ = 0.0, bump_step_v_ = 0.0;
  Gain bump_K_ = Gain::Zero();
  State bump_ref_ = State::Zero();
  /// v with the transfer's offset (the first Step: the old law's command
  /// minus the new law's on the estimate e; then faded)
  template <class L>
  double Bump(const L& law, double v, const double* e) noexcept {
    if constexpr (std::is_same_v<L, StationaryLaw>) {
      if (bump_pending_) {
        bump_pending_ = false;
        // (on top of what an earlier transfer had left to fade)
        // (the new law at the reference in effect at the change: a ramp
        // moves it on smoothly by itself)
        bump_v_ += StateFeedback(bump_K_, bump_ref_, e[0], e[1], e[2], e[3], e[4], e[5]) -
                   StateFeedback(law.K(), bump_ref_, e[0], e[1], e[2], e[3], e[4], e[5]);
      }
      const double u = v + bump_v_;
      // fade: at most bump_step_v_ closer to 0 a period
      bump_v_ = bump_v_ > 0.0 ? std::max(0.0, bump_v_ - bump_step_v_)
                              : std::min(0.0, bump_v_ + bump_step_v_);
      if (bump_v_ == 0.0) bump_active_ = false;
      return u;
    } else {
      bump_active_ = false;
      return v;
    }
  }
};

inline void Controller::Reset(const Measurement& first) noexcept {
  double y[3];
  Readings(first, y);
  last_u_v_ = 0.0;
  std::visit(
      [&](auto& e, auto& law) {
        law.Reset();
        e.Reset(y[0], y[1], y[2], law.FirstReference());
      },
      estimator_, law_);
}

// One period of an estimator E and a law L: the estimate, the command, the
// limits. Inline so that a loop's period compiles into one piece: the
// estimate stays in registers between the estimator and the law (a vector
// written element by element and read back whole stalls store-to-load
// forwarding, hence the scalars).
template <class E, class L>
[[gnu::always_inline]] inline ControllerOutput Controller::StepWith(E& est, L& law,
                                                                    const Measurement& m, double y0,
                                                                    double y1, double y2) noexcept {
  ControllerOutput out;
  if constexpr (std::is_same_v<E, ErrorRateFilters> && std::is_same_v<L, StationaryLaw>) {
    __builtin_unreachable();  // (never chosen: the tracking error needs a schedule)
  } else {
    const LawPeriod p = law.Begin();
    double e[6];
    if constexpr (!E::kReadsPositions) {
      // the ideal loop: the exact state, the law alone (no limit, no test
      // signal); a measurement without the state reads NaN, which the
      // supervisor trips on
      est.Estimate(m, 0.0, 0.0, 0.0, p, e);
      out.estimate << e[0], e[1], e[2], e[3], e[4], e[5];
      out.planned = p.planned;
      out.u_v = law.Feedback(p, e);
      if (bump_active_) [[unlikely]]
        out.u_v = Bump(law, out.u_v, e);
      out.saturated = false;
      last_u_v_ = out.u_v;
      CatchEarly(est, law, e);
      return out;
    } else {
      double v;
      if constexpr (std::is_same_v<E, SteadyKalman> && std::is_same_v<L, StationaryLaw>) {
        if (est.primed()) {
          // the law folded into the update: from the last estimate, the
          // readings and the last command, before the update overwrites the first
          v = est.FoldedLaw(y0, y1, y2);
          est.Estimate(m, y0, y1, y2, p, e);
        } else {
          est.Estimate(m, y0, y1, y2, p, e);
          v = law.Feedback(p, e);
        }
      } else {
        est.Estimate(m, y0, y1, y2, p, e);
        v = law.Feedback(p, e);
      }
      out.estimate << e[0], e[1], e[2], e[3], e[4], e[5];
      out.planned = p.planned;
      if (bump_active_) [[unlikely]]
        v = Bump(law, v, e);
      Limit(law.WithSignal(p, v), out);
      est.Applied(out.u_v);
      CatchEarly(est, law, e);
      return out;
    }
  }
}

[[gnu::always_inline]] inline ControllerOutput Controller::Step(const Measurement& m) noexcept {
  // the stationary law with eq 32's filters (the paper's loop: every
  // balance) or with the exact state (the ideal loop: the batches and the
  // basins), each on a path of its own
  double y[3];
  Readings(m, y);
  if (StationaryLaw* law = std::get_if<StationaryLaw>(&law_)) [[likely]] {
    if (RateFilters* e = std::get_if<RateFilters>(&estimator_)) [[likely]] {
      return StepWith(*e, *law, m, y[0], y[1], y[2]);
    }
    if (FullStateEstimator* e = std::get_if<FullStateEstimator>(&estimator_)) {
      return StepWith(*e, *law, m, y[0], y[1], y[2]);
    }
  }
  // (the readings as scalars: in registers, not re-read from the measurement
  // the caller has just written, which stalls store-to-load forwarding)
  return StepAnyPair(m, y[0], y[1], y[2]);
}

// the other pairs: a visit of the estimator (libstdc++ compiles it into a
// switch; a visit of two variants at once calls through a table) and the
// law by its index, each pair's period inlined into its case, the whole out
// of the caller's loop (its code would crowd the paper's path)
[[gnu::noinline]] inline ControllerOutput Controller::StepAnyPair(const Measurement& m, double y0,
                                                                  double y1, double y2) noexcept {
  // the swing-up's pairs first, spelled out (std::visit's call wrappers are
  // not always inlined into a case this large, and a call per period costs
  // what the period does)
  if (ScheduleLaw* law = std::get_if<ScheduleLaw>(&law_)) {
    if (FiltersThenKalman* e = std::get_if<FiltersThenKalman>(&estimator_)) {
      return StepWith(*e, *law, m, y0, y1, y2);
    }
    if (ErrorRateFilters* e = std::get_if<ErrorRateFilters>(&estimator_)) {
      return StepWith(*e, *law, m, y0, y1, y2);
    }
  }
  return std::visit(
      [&](auto& e) __attribute__((always_inline)) {
        if (ScheduleLaw* law = std::get_if<ScheduleLaw>(&law_)) {
          return StepWith(e, *law, m, y0, y1, y2);
        }
        return StepWith(e, *std::get_if<StationaryLaw>(&law_), m, y0, y1, y2);
      },
      estimator_);
}

}  // namespace cpdip
