#pragma once
/// @file
/// The rig's computer, once per sample period: what the DS1103 ran in the
/// paper's Section 4 (Fig 5's Simulink model), as one component that the
/// simulator and a real-time loop both call.
///
/// Each period k, with the encoder readings y_k = [x, th1, th2] (m, rad):
///
///   xh_k = [y_k, H(y)_k]                         the estimate (eq 32 filters on y)
///   v_k  = -K (xh_k - x_ref) + d(t_k)            d: an optional test signal (Fig 8)
///   u_k  = sat_{+-Umax}(slew(v_k, u_{k-1}))      V, held for the period
///
/// u = -K x as in MATLAB, python-control and Drake; the state order is
/// [x, th1, th2, xd, th1d, th2d] (docs/CONVENTIONS.md). With
/// `full_state`, the measurement carries the whole state and xh_k is that
/// state (the ideal loop: same law, no filters).
///
/// Constant parameters (ControllerParams, validated once) are apart from the
/// working memory (the filters' states and the last command), as in MuJoCo's
/// mjModel/mjData: Reset() clears the memory, Step() is noexcept and
/// allocation-free, so a real-time thread may call it.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include "cpdip/control/derivative_filter.hpp"
#include "cpdip/core/types.hpp"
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
  /// `periods` periods passed without a Step (a real-time loop's skipped
  /// deadlines): the schedule and the test signal move on by as many.
  void Skip(std::int64_t periods) noexcept {
    if (periods > 0) memory_.period += periods;
  }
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

 private:
  const ControllerParams params_;
  const TestSignal::Periods signal_;  ///< the test signal in whole periods
  // working memory
  ControllerOutput StepTracking(const Measurement& m) noexcept;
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
  }

  struct Memory {
    DerivativeFilter x, th1, th2;
    double last_u_v = 0.0;
    std::int64_t period = 0;  ///< periods since Reset (the schedule's, the test signal's index)
    bool caught = false;      ///< the schedule has ended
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
  memory_.period = 0;
  memory_.caught = false;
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
    if (s.filter_tracking_error) {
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
    return out;
  }
  Limit(v, out);
  return out;
}

inline ControllerOutput Controller::Step(const Measurement& m) noexcept {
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
  const double xd = memory_.x.Step(x), th1d = memory_.th1.Step(th1), th2d = memory_.th2.Step(th2);
  out.estimate << x, th1, th2, xd, th1d, th2d;
  // the law, the test signal of this period, then the slew and range limits
  const std::int64_t k = memory_.period++;
  const double v = Law(params_, x, th1, th2, xd, th1d, th2d) +
                   TestSignal::VoltageAt(k, signal_, params_.test_signal.impulse_amplitude_v);
  Limit(v, out);
  return out;
}

}  // namespace cpdip
