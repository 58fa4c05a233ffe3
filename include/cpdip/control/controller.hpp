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

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string_view>
#include <vector>

#include "cpdip/control/derivative_filter.hpp"
#include "cpdip/core/types.hpp"
#include "cpdip/model/euler_lagrange.hpp"
#include "cpdip/model/rig.hpp"

namespace cpdip {

/// The gain of u = -K (x - x_ref) on [x, th1, th2, xd, th1d, th2d].
using Gain = Eigen::Matrix<double, 1, 6>;

/// One reading of the rig's sensors, stamped with the time it was taken.
struct Measurement {
  double t_s = 0.0;  ///< when the encoders were read, s (the plant's clock)
  /// x (m), th1, th2 (rad); or, with `in_counts`, the three encoders' counts
  Eigen::Vector3d positions = Eigen::Vector3d::Zero();
  bool in_counts = false;
  /// The whole state, for the ideal full-state loop (a simulated plant only).
  State full_state = State::Zero();
  bool has_full_state = false;
  /// false: the plant says this reading is not to be trusted (a lost link,
  /// an encoder fault); the supervisor trips on it.
  bool healthy = true;
};

/// Periodic rectangular impulses added to the command before its limit, as
/// the paper's Fig 8 test added them on the DS1103. Times in s; 0 V: none.
/// The signal is sampled at the controller's period: on in the periods k
/// (counted from the controller's Reset, k = 0 its first Step) with k >= S
/// and (k - S) mod P < W, where S, P and W are the start, period and width
/// in whole periods (rounded to the nearest; P at least 1). Counting periods
/// rather than reading a clock, an impulse of 0.2 s at 1 ms is 200 periods
/// every time, and the generated C (codegen/) computes the same integers.
struct TestSignal {
  double impulse_amplitude_v = 0.0;
  double impulse_period_s = 4.0;
  double impulse_width_s = 0.2;
  double impulse_start_s = 2.0;  ///< the first impulse begins here
  struct Periods {
    std::int64_t start = 0, period = 1, width = 0;
  };
  /// S, P, W at the controller's period `period_s` (P at least 1).
  Periods InPeriods(double period_s) const noexcept {
    const auto whole = [period_s](double t) {
      return static_cast<std::int64_t>(std::llround(std::clamp(t / period_s, -4e18, 4e18)));
    };
    return {whole(impulse_start_s), std::max<std::int64_t>(1, whole(impulse_period_s)),
            whole(impulse_width_s)};
  }
  /// The signal in period k: the amplitude while k >= S and (k - S) mod P < W.
  static double VoltageAt(std::int64_t k, const Periods& p, double amplitude_v) noexcept {
    if (amplitude_v == 0.0 || k < p.start) return 0.0;
    return (k - p.start) % p.period < p.width ? amplitude_v : 0.0;
  }
};

/// A time-varying law along a planned motion (the swing-up, docs/swingup.md),
/// sampled at the controller's period: for the k-th period after Reset,
/// k = 0 .. samples() - 1,
///
///   u_k = u[k] - K[k] (xh_k - x[k])
///
/// and from period samples() on the stationary law of ControllerParams (the
/// catch). Built before the loop starts (swingup::TrackPlan); constant
/// after, shared by the copies of the parameters.
struct TrackingSchedule {
  double period_s = 1e-3;  ///< the samples' spacing: the controller's period
  std::vector<State> x;    ///< samples() + 1 planned states; the last is where the plan ends
  std::vector<double> u;   ///< samples() planned commands, V
  std::vector<Gain> K;     ///< samples() gains on xh - x[k]
  /// true: the rates are estimated on the tracking error, x_plan_d +
  /// H(y - y_plan); false: eq 32's filters on the readings, H(y), as when
  /// balancing (their lag at swing-up speeds is what the first avoids)
  bool filter_tracking_error = true;
  int samples() const { return static_cast<int>(u.size()); }
  /// InputError unless the sizes agree, every number is finite, there is at
  /// least one sample and the period is `period_s`.
  void Validate(double controller_period_s) const;
};

/// How the controller estimates the state from the three positions
/// (docs/estimation.md).
enum class EstimatorKind {
  kFilters,         ///< "filters": eq 32's filtered derivatives of the readings (the paper's)
  kKalman,          ///< "kalman": the steady-state Kalman filter of the sampled upright model
  kExtendedKalman,  ///< "ekf": an extended Kalman filter on the nonlinear model
};
std::string_view ToString(EstimatorKind kind);
/// "filters", "kalman" or "ekf"; nullopt for anything else.
std::optional<EstimatorKind> ParseEstimatorKind(std::string_view name);

/// The model-based estimators' constants (control/kalman.hpp designs them;
/// sim/'s EffectiveControllerParams builds them for a configuration). Each
/// period k, with the command u_k-1 the plant got in the last period:
///
///   x_k|k-1 = Ad x_k-1|k-1 + Bd u_k-1             (EKF: one RK4 step of the model)
///   x_k|k   = x_k|k-1 + L (y_k - C x_k|k-1)       C = [I3 0]
///
/// the EKF's gain from its own covariance, propagated with the step's
/// Jacobian (by forward differences) and W, and updated with V (Joseph form).
/// The first period after Reset takes x = [y_0, 0, 0, 0] (at rest, as the
/// filters start), and the EKF's covariance P0.
struct EstimatorModel {
  Eigen::Matrix<double, 6, 6> Ad = Eigen::Matrix<double, 6, 6>::Identity();
  Eigen::Matrix<double, 6, 1> Bd = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Matrix<double, 6, 3> L = Eigen::Matrix<double, 6, 3>::Zero();
  // the EKF's
  std::shared_ptr<const EulerLagrangeModel> model;  ///< the nonlinear model; null: no EKF
  ActuatorParams actuator;                          ///< volts to force on the cart
  Eigen::Matrix<double, 6, 6> W = Eigen::Matrix<double, 6, 6>::Zero();   ///< process noise
  Eigen::Matrix3d V = Eigen::Matrix3d::Identity();                       ///< measurement noise
  Eigen::Matrix<double, 6, 6> P0 = Eigen::Matrix<double, 6, 6>::Zero();  ///< the first covariance
};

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
  /// Validates the parameters (InputError) and derives the filters.
  explicit Controller(const ControllerParams& params);
  const ControllerParams& params() const { return params_; }

  /// Clears the working memory: the filters start at rest on `first` (as if
  /// the rig had stood there forever), the last command is 0 V.
  void Reset(const Measurement& first) noexcept;
  /// One sample period: the estimate, the law, the limits.
  ControllerOutput Step(const Measurement& m) noexcept;
  /// With a schedule: whether its end has been reached (the stationary law
  /// holds from then on); false without one.
  bool caught() const noexcept { return memory_.caught; }
  /// The command the plant got in this period, after the supervisor (0 V
  /// while disarmed or tripped): what a model-based estimator predicts with
  /// in the next Step. Step takes its own command as applied until told
  /// otherwise; loop/period.hpp's StepPeriod and the runtime tell it.
  void Applied(double u_v) noexcept { memory_.applied_u_v = u_v; }
  /// `periods` periods passed without a Step (a real-time loop's skipped
  /// deadlines): the schedule and the test signal move on by as many, and a
  /// model-based estimate is predicted over them (at most kMaxSkipPredicted;
  /// past that it stays where it is, and the loop's own checks judge it).
  void Skip(std::int64_t periods) noexcept;
  static constexpr std::int64_t kMaxSkipPredicted = 100;
  /// With a schedule not yet ended: the plan's state of the next Step's
  /// period (what a silent plant is predicted about); null otherwise.
  const State* upcoming() const noexcept {
    if (!params_.tracking || memory_.caught) return nullptr;
    const TrackingSchedule& s = *params_.tracking;
    const auto n = static_cast<std::int64_t>(s.samples());
    return &s.x[static_cast<std::size_t>(memory_.period < n ? memory_.period : n)];
  }

  /// The law alone: -K (xh - x_ref), before any limit. The ideal loop and
  /// Step evaluate exactly this expression, summed in a fixed order: the
  /// order of Eigen's SSE2 dot product, ((k4 e4 + k2 e2) + k0 e0) +
  /// ((k5 e5 + k3 e3) + k1 e1), so that results stay what they were when the
  /// law was written as Eigen's product (tested bit for bit).
  static double Law(const ControllerParams& p, const State& xh) noexcept {
    return Law(p, xh[0], xh[1], xh[2], xh[3], xh[4], xh[5]);
  }
  static double Law(const ControllerParams& p, double x, double th1, double th2, double xd,
                    double th1d, double th2d) noexcept {
    const auto& k = p.K;
    const auto& r = p.x_ref;
    const double even = (k[4] * (th1d - r[4]) + k[2] * (th2 - r[2])) + k[0] * (x - r[0]);
    const double odd = (k[5] * (th2d - r[5]) + k[3] * (xd - r[3])) + k[1] * (th1 - r[1]);
    return -(even + odd);
  }

  /// the model-based estimators' matrices, copied out of estimator_model
  /// (column-major): the period reads them without an indirection
  struct Linear {
    double ad[36] = {}, bd[6] = {}, l[18] = {};
    double m[36] = {}, n[6] = {};  ///< (I - L C) Ad, (I - L C) Bd
    /// the law on the update, -K (x_k|k - x_ref) = gx x_k-1|k-1 + gy y_k
    /// + gu u_k-1 + c: gx = -K M, gy = -K L, gu = -K N, c = K x_ref
    double gx[6] = {}, gy[3] = {}, gu = 0.0, c = 0.0;
  };
  /// Linear's numbers for `p` (what the Controller runs, and what the
  /// generated C writes as its constants); zeros without an estimator_model.
  static Linear LinearOf(const ControllerParams& p);

 private:
  const ControllerParams params_;
  const TestSignal::Periods signal_;  ///< the test signal in whole periods
  const Linear linear_;
  // working memory
  ControllerOutput StepTracking(const Measurement& m) noexcept;
  /// a model-based estimate e[6] from the readings y0..y2 (the first period
  /// after Reset: at rest on them), by the Kalman filter or the EKF
  void Estimate(double y0, double y1, double y2, double* e) noexcept;
  void KalmanUpdate(double y0, double y1, double y2, double* e) noexcept;
  double KalmanLaw(double y0, double y1, double y2) const noexcept;
  void EkfUpdate(double y0, double y1, double y2, double* e) noexcept;
  /// the model-based prediction x_k|k-1 of the next period from memory_.xh
  void KalmanPredict(double* p) const noexcept;
  /// the slew and range limits on the law's v: out.u_v, out.saturated
  void Limit(double v, ControllerOutput& out) noexcept {
    double u = v;
    if (params_.max_slew_v_per_s < std::numeric_limits<double>::infinity()) {
      const double step = params_.max_slew_v_per_s * params_.period_s;
      u = std::clamp(u, memory_.last_u_v - step, memory_.last_u_v + step);
    }
    u = std::clamp(u, -params_.max_voltage_v, params_.max_voltage_v);
    out.u_v = u;
    out.saturated = std::abs(u) >= params_.max_voltage_v || u != v;
    memory_.last_u_v = u;
    memory_.applied_u_v = u;
  }

  struct Memory {
    DerivativeFilter x, th1, th2;
    double last_u_v = 0.0;
    std::int64_t period = 0;  ///< periods since Reset (the schedule's, the test signal's index)
    bool caught = false;      ///< the schedule has ended
    // the model-based estimators'
    double applied_u_v = 0.0;  ///< the command the plant got last
    bool fresh = true;         ///< the next Step is the first
    double xh[6] = {};         ///< x_k|k
    Eigen::Matrix<double, 6, 6> P = Eigen::Matrix<double, 6, 6>::Zero();  ///< the EKF's
  } memory_;
};

// Inline so that a loop's period compiles into one piece: the estimate stays
// in registers between the filters and the law.
inline void Controller::Reset(const Measurement& first) noexcept {
  const Eigen::Vector3d y =
      first.in_counts
          ? Eigen::Vector3d(
                (first.positions + params_.zero_counts).cwiseProduct(params_.resolution))
          : first.positions;
  memory_.last_u_v = 0.0;
  memory_.applied_u_v = 0.0;
  memory_.period = 0;
  memory_.caught = false;
  memory_.fresh = true;
  if (params_.estimator != EstimatorKind::kFilters) {
    for (int i = 0; i < 6; ++i) memory_.xh[i] = i < 3 ? y[i] : 0.0;
    if (params_.estimator_model) memory_.P = params_.estimator_model->P0;
    return;
  }
  if (params_.tracking && params_.tracking->filter_tracking_error) {
    // the filters on the tracking error, at rest on the first period's
    const State& r = params_.tracking->x.front();
    memory_.x.Reset(y[0] - r[0]);
    memory_.th1.Reset(y[1] - r[1]);
    memory_.th2.Reset(y[2] - r[2]);
    return;
  }
  memory_.x.Reset(y[0]);
  memory_.th1.Reset(y[1]);
  memory_.th2.Reset(y[2]);
}

// The swing: the period's sample of the schedule (or, once it has ended,
// its last state as the filters' reference and the stationary law). The
// period count, not the measurement's time, indexes it: the loop calls Step
// once a period, with a predicted measurement when the plant is silent.
[[gnu::always_inline]] inline ControllerOutput Controller::StepTracking(
    const Measurement& m) noexcept {
  const TrackingSchedule& s = *params_.tracking;
  const std::int64_t n = s.samples();
  const std::int64_t k = memory_.period < n ? memory_.period : n;
  memory_.caught = k >= n;
  if (memory_.period <= n) ++memory_.period;  // (a Skip past the end: k stays n)
  const State& r = s.x[static_cast<std::size_t>(k)];
  ControllerOutput out;
  // the estimate as scalars (as Step's: a vector written element by element
  // and read back whole stalls store-to-load forwarding)
  double e[6];
  if (params_.full_state) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    for (int i = 0; i < 6; ++i) e[i] = m.has_full_state ? m.full_state[i] : nan;
  } else {
    const double* res = params_.resolution.data();
    const double* zc = params_.zero_counts.data();
    e[0] = m.in_counts ? (m.positions[0] + zc[0]) * res[0] : m.positions[0];
    e[1] = m.in_counts ? (m.positions[1] + zc[1]) * res[1] : m.positions[1];
    e[2] = m.in_counts ? (m.positions[2] + zc[2]) * res[2] : m.positions[2];
    if (params_.estimator != EstimatorKind::kFilters) {
      Estimate(e[0], e[1], e[2], e);
    } else if (s.filter_tracking_error) {
      e[3] = r[3] + memory_.x.Step(e[0] - r[0]);
      e[4] = r[4] + memory_.th1.Step(e[1] - r[1]);
      e[5] = r[5] + memory_.th2.Step(e[2] - r[2]);
    } else {
      e[3] = memory_.x.Step(e[0]);
      e[4] = memory_.th1.Step(e[1]);
      e[5] = memory_.th2.Step(e[2]);
    }
  }
  out.estimate << e[0], e[1], e[2], e[3], e[4], e[5];
  double v;
  if (memory_.caught) {
    v = Law(params_, e[0], e[1], e[2], e[3], e[4], e[5]);
  } else {
    const double* K = s.K[static_cast<std::size_t>(k)].data();
    const double even = (K[4] * (e[4] - r[4]) + K[2] * (e[2] - r[2])) + K[0] * (e[0] - r[0]);
    const double odd = (K[5] * (e[5] - r[5]) + K[3] * (e[3] - r[3])) + K[1] * (e[1] - r[1]);
    v = s.u[static_cast<std::size_t>(k)] - (even + odd);
    out.planned = &r;
  }
  if (params_.full_state) {
    out.u_v = v;
    memory_.last_u_v = v;
    memory_.applied_u_v = v;
    return out;
  }
  Limit(v, out);
  return out;
}

// The Kalman filter's period as plain loops in a fixed order (the generated
// C writes the same loops, so that it is bit for bit this in double):
// p_i = ((Bd_i u + Ad_i0 x_0) + Ad_i1 x_1) + ... + Ad_i5 x_5.
inline void Controller::KalmanPredict(double* p) const noexcept {
  const double u = memory_.applied_u_v;
  for (int i = 0; i < 6; ++i) p[i] = linear_.bd[i] * u;
  for (int j = 0; j < 6; ++j) {
    const double xj = memory_.xh[j];
    for (int i = 0; i < 6; ++i) p[i] += linear_.ad[6 * j + i] * xj;
  }
}

// The update in one matrix product, x_k|k = M x_k-1|k-1 + L y_k + N u_k-1
// with M = (I - L C) Ad and N = (I - L C) Bd (the prediction folded in),
// summed as
//   x_i = ((((L_i0 y0 + L_i1 y1) + L_i2 y2) + ((M_i0 x0 + M_i1 x1) + M_i2 x2))
//          + ((M_i3 x3 + M_i4 x4) + M_i5 x5)) + N_i u
// (the generated C sums the same terms in the same order): the chains from
// one period's estimate and command to the next estimate are then short.
[[gnu::always_inline]] inline void Controller::KalmanUpdate(double y0, double y1, double y2,
                                                            double* e) noexcept {
  const double u = memory_.applied_u_v;
  const Linear& k = linear_;
  const double* x = memory_.xh;
  double a[6], b[6];
  for (int i = 0; i < 6; ++i) {
    a[i] = ((k.l[i] * y0 + k.l[6 + i] * y1) + k.l[12 + i] * y2) +
           ((k.m[i] * x[0] + k.m[6 + i] * x[1]) + k.m[12 + i] * x[2]);
  }
  for (int i = 0; i < 6; ++i) b[i] = (k.m[18 + i] * x[3] + k.m[24 + i] * x[4]) + k.m[30 + i] * x[5];
  for (int i = 0; i < 6; ++i) e[i] = memory_.xh[i] = (a[i] + b[i]) + k.n[i] * u;
}

// u = -K (x_k|k - x_ref) with x_k|k's expression substituted (Linear's gx,
// gy, gu, c: algebraically the law on the update's estimate; its rounding
// differs), summed as (((c + gy y) + (gx x)_0..2) + (gx x)_3..5) + gu u: the
// command then waits on the last command by one product and one sum only.
[[gnu::always_inline]] inline double Controller::KalmanLaw(double y0, double y1,
                                                           double y2) const noexcept {
  const Linear& k = linear_;
  const double* x = memory_.xh;
  const double a = ((k.c + k.gy[0] * y0) + k.gy[1] * y1) + k.gy[2] * y2;
  const double b = (k.gx[0] * x[0] + k.gx[1] * x[1]) + k.gx[2] * x[2];
  const double d = (k.gx[3] * x[3] + k.gx[4] * x[4]) + k.gx[5] * x[5];
  return ((a + b) + d) + k.gu * memory_.applied_u_v;
}

[[gnu::always_inline]] inline void Controller::Estimate(double y0, double y1, double y2,
                                                        double* e) noexcept {
  if (memory_.fresh) {
    // the first period: at rest on the readings, as the filters start
    memory_.fresh = false;
    memory_.xh[0] = y0;
    memory_.xh[1] = y1;
    memory_.xh[2] = y2;
    memory_.xh[3] = memory_.xh[4] = memory_.xh[5] = 0.0;
    for (int i = 0; i < 6; ++i) e[i] = memory_.xh[i];
    return;
  }
  if (params_.estimator == EstimatorKind::kKalman) {
    KalmanUpdate(y0, y1, y2, e);
  } else {
    EkfUpdate(y0, y1, y2, e);
  }
}

[[gnu::always_inline]] inline ControllerOutput Controller::Step(const Measurement& m) noexcept {
  if (params_.tracking) return StepTracking(m);
  ControllerOutput out;
  if (params_.full_state) {
    // the ideal loop: exact state, the law alone (no limit, no test signal);
    // a measurement without the state reads NaN, which the supervisor trips on
    if (m.has_full_state) {
      out.estimate = m.full_state;
    } else {
      out.estimate.setConstant(std::numeric_limits<double>::quiet_NaN());
    }
    out.u_v = Law(params_, out.estimate);
    out.saturated = false;
    memory_.last_u_v = out.u_v;
    memory_.applied_u_v = out.u_v;
    return out;
  }
  // the estimate: the readings and eq 32's rates of them, as scalars (a
  // vector written element by element and read back whole stalls
  // store-to-load forwarding)
  const double* res = params_.resolution.data();
  const double* zc = params_.zero_counts.data();
  const double x = m.in_counts ? (m.positions[0] + zc[0]) * res[0] : m.positions[0];
  const double th1 = m.in_counts ? (m.positions[1] + zc[1]) * res[1] : m.positions[1];
  const double th2 = m.in_counts ? (m.positions[2] + zc[2]) * res[2] : m.positions[2];
  double v;
  if (params_.estimator == EstimatorKind::kFilters) {
    const double xd = memory_.x.Step(x), th1d = memory_.th1.Step(th1), th2d = memory_.th2.Step(th2);
    out.estimate << x, th1, th2, xd, th1d, th2d;
    v = Law(params_, x, th1, th2, xd, th1d, th2d);
  } else if (params_.estimator == EstimatorKind::kKalman && !memory_.fresh) {
    // the law folded into the update: from the last estimate, the readings
    // and the last command (KalmanLaw), before the update overwrites the first
    v = KalmanLaw(x, th1, th2);
    double e[6];
    KalmanUpdate(x, th1, th2, e);
    out.estimate << e[0], e[1], e[2], e[3], e[4], e[5];
  } else {
    double e[6];
    Estimate(x, th1, th2, e);
    out.estimate << e[0], e[1], e[2], e[3], e[4], e[5];
    v = Law(params_, e[0], e[1], e[2], e[3], e[4], e[5]);
  }
  // the test signal of this period, then the slew and range limits
  const std::int64_t k = memory_.period++;
  v += TestSignal::VoltageAt(k, signal_, params_.test_signal.impulse_amplitude_v);
  Limit(v, out);
  return out;
}

}  // namespace cpdip
