#pragma once
/// @file
/// The controller's laws: each kind of law from the estimate to the command
/// is one type, all with the one interface below, which
/// control/controller.hpp composes with an estimator
/// (control/estimators.hpp) without a virtual call or an allocation per
/// period. A law L has, all noexcept and allocation-free:
///
///   LawPeriod Begin()                      this period's index and references
///                                          (advances the law's clock)
///   double Feedback(const LawPeriod&, const double* e)
///                                          the command from the estimate e[6]
///   double WithSignal(const LawPeriod&, double v)
///                                          plus a test signal (the identity
///                                          for a law without one)
///   void Reset()                           back to its first period
///   const State* FirstReference()          the reference of that period (an
///                                          estimator's start), or null
///   void Skip(std::int64_t periods)        periods passed without a Step
///   bool caught()                          the stationary law holds now
///   const State* upcoming()                the next period's planned state, or null
///
/// A new kind of law is a new type here and one line of the Controller's
/// choice of parts.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <vector>

#include "cpdip/control/excitation.hpp"
#include "cpdip/core/types.hpp"

namespace cpdip {

/// Periodic rectangular impulses added to the command before its limit, as
/// the paper's Fig 8 test added them on the DS1103. Times in s; 0 V: none.
/// The signal is sampled at the controller's period: on in the periods k
/// (counted from the controller's Reset, k = 0 its first Step) with k >= S
/// and (k - S) mod P < W, where S, P and W are the start, period and width
/// in whole periods (rounded to the nearest; P at least 1). Counting periods
/// rather than reading a clock, an impulse of 0.2 s at 1 ms is 200 periods
/// every time, and the generated C (codegen/) computes the same integers.
struct TestSignal {
  /// an identification's excitation (control/excitation.hpp), added beside
  /// the impulses; null: none
  std::shared_ptr<const Excitation> excitation;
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
  /// The linearisation the gains came from (empty: not kept): for each
  /// sample k, x_{k+1} - x[k+1] ~ Phi[k] (x_k - x[k]) + Gamma[k] (u_k - u[k]),
  /// the zero-order hold of the model's Jacobians at (x[k], u[k]) over one
  /// period. The time-varying Kalman filter along the plan (EstimatorKind::
  /// kPlanKalman) predicts with it; samples() of each, or none.
  std::vector<Matrix6> Phi;
  std::vector<Vector6> Gamma;
  /// true: the rates are estimated on the tracking error, x_plan_d +
  /// H(y - y_plan); false: eq 32's filters on the readings, H(y), as when
  /// balancing (their lag at swing-up speeds is what the first avoids)
  bool filter_tracking_error = true;
  int samples() const { return static_cast<int>(u.size()); }
  /// InputError unless the sizes agree, every number is finite, there is at
  /// least one sample and the period is `period_s`.
  void Validate(double controller_period_s) const;
};

/// One period of a law: its index since Reset (while a schedule is
/// tracked: the sample of `schedule`), the reference an estimator may
/// estimate about (null: none), the planned state the supervisor checks the
/// tracking error against (null: none), and the schedule tracked in this
/// period (null: none, or caught), valid until the period ends.
struct LawPeriod {
  std::int64_t k = 0;
  const State* reference = nullptr;
  const State* planned = nullptr;
  const TrackingSchedule* schedule = nullptr;
};

/// u = -K (e - x_ref), summed in a fixed order: the order of Eigen's SSE2
/// dot product, ((k4 e4 + k2 e2) + k0 e0) + ((k5 e5 + k3 e3) + k1 e1), so
/// that results stay what they were when the law was written as Eigen's
/// product (tested bit for bit), and the generated C sums the same.
[[gnu::always_inline]] inline double StateFeedback(const Gain& K, const State& r, double x,
                                                   double th1, double th2, double xd, double th1d,
                                                   double th2d) noexcept {
  const auto& k = K;
  const double even = (k[4] * (th1d - r[4]) + k[2] * (th2 - r[2])) + k[0] * (x - r[0]);
  const double odd = (k[5] * (th2d - r[5]) + k[3] * (xd - r[3])) + k[1] * (th1 - r[1]);
  return -(even + odd);
}

/// The stationary law u = -K (xh - x_ref) + d_k, d the test signal.
class StationaryLaw {
 public:
  StationaryLaw(const Gain& K, const State& x_ref, const TestSignal& signal, double period_s)
      : K_(K),
        x_ref_(x_ref),
        signal_(signal.InPeriods(period_s)),
        amplitude_v_(signal.impulse_amplitude_v),
        excitation_(signal.excitation) {}
  [[gnu::always_inline]] LawPeriod Begin() noexcept { return {period_++, nullptr, nullptr}; }
  [[gnu::always_inline]] double Feedback(const LawPeriod&, const double* e) const noexcept {
    return StateFeedback(K_, x_ref_, e[0], e[1], e[2], e[3], e[4], e[5]);
  }
  [[gnu::always_inline]] double WithSignal(const LawPeriod& p, double v) const noexcept {
    const double d = TestSignal::VoltageAt(p.k, signal_, amplitude_v_);
    return excitation_ ? v + d + excitation_->VoltageAt(p.k) : v + d;
  }
  void Reset() noexcept { period_ = 0; }
  const State* FirstReference() const noexcept { return nullptr; }
  void Skip(std::int64_t periods) noexcept { period_ += periods; }
  bool caught() const noexcept { return false; }
  const State* upcoming() const noexcept { return nullptr; }
  /// A running loop's change (Controller::Retune): the gain, the reference,
  /// the impulses' amplitude (0: off; their timing stays the scenario's).
  void Retune(const Gain& K, const State& x_ref, double amplitude_v) noexcept {
    K_ = K;
    x_ref_ = x_ref;
    amplitude_v_ = amplitude_v;
  }
  void SetReference(const State& x_ref) noexcept { x_ref_ = x_ref; }
  const Gain& K() const noexcept { return K_; }
  const State& x_ref() const noexcept { return x_ref_; }

 private:
  Gain K_;
  State x_ref_;
  TestSignal::Periods signal_;
  double amplitude_v_;
  std::shared_ptr<const Excitation> excitation_;
  std::int64_t period_ = 0;
};

/// A schedule tracked from the first period after Reset, then, from its end
/// on, the stationary law (the catch; no test signal during a swing-up).
/// The period count, not the measurement's time, indexes it: the loop calls
/// Step once a period, with a predicted measurement when the plant is silent.
///
/// A replanned schedule replaces the one in use at a period boundary
/// (Switch): its sample 0 is the period it was planned in, `origin`, so
/// that in period k it is at sample k - origin. The switch swaps a pointer
/// (no allocation; the schedule it replaces is handed back, for the caller
/// to release where freeing memory is allowed).
class ScheduleLaw {
 public:
  /// `catch_region`: the early catch's half-widths about x_ref (zero: none;
  /// ControllerParams::catch_region).
  ScheduleLaw(std::shared_ptr<const TrackingSchedule> schedule, const Gain& K, const State& x_ref,
              const State& catch_region = State::Zero())
      : schedule_(std::move(schedule)),
        K_(K),
        x_ref_(x_ref),
        region_(catch_region),
        catches_early_((catch_region.array() > 0.0).any()),
        n_(schedule_->samples()) {}
  [[gnu::always_inline]] LawPeriod Begin() noexcept {
    const std::int64_t local = period_ - origin_;
    const std::int64_t k = early_ || local >= n_ ? n_ : local;
    caught_ = k >= n_;
    if (local <= n_) ++period_;  // (a Skip past the end: k stays n)
    const State* r = &schedule_->x[static_cast<std::size_t>(k)];
    return {k, r, caught_ ? nullptr : r, caught_ ? nullptr : schedule_.get()};
  }
  [[gnu::always_inline]] double Feedback(const LawPeriod& p, const double* e) const noexcept {
    if (caught_) return StateFeedback(K_, x_ref_, e[0], e[1], e[2], e[3], e[4], e[5]);
    const State& r = *p.reference;
    const auto k = static_cast<std::size_t>(p.k);
    const double* K = schedule_->K[k].data();
    const double even = (K[4] * (e[4] - r[4]) + K[2] * (e[2] - r[2])) + K[0] * (e[0] - r[0]);
    const double odd = (K[5] * (e[5] - r[5]) + K[3] * (e[3] - r[3])) + K[1] * (e[1] - r[1]);
    return schedule_->u[k] - (even + odd);
  }
  double WithSignal(const LawPeriod&, double v) const noexcept { return v; }
  /// The early catch: whether the estimate `e` of this period is inside the
  /// region while the schedule runs (never without a region).
  [[gnu::always_inline]] bool InCatchRegion(const double* e) const noexcept {
    if (!catches_early_ || caught_ || early_) return false;
    const double* h = region_.data();
    const double* r = x_ref_.data();
    return std::abs(e[0] - r[0]) <= h[0] && std::abs(e[1] - r[1]) <= h[1] &&
           std::abs(e[2] - r[2]) <= h[2] && std::abs(e[3] - r[3]) <= h[3] &&
           std::abs(e[4] - r[4]) <= h[4] && std::abs(e[5] - r[5]) <= h[5];
  }
  /// The stationary law from the next period on (the early catch); its
  /// reference is the schedule's end, which is returned.
  const State& CatchNow() noexcept {
    early_ = true;
    return schedule_->x.back();
  }
  void Reset() noexcept {
    if (first_) schedule_ = std::move(first_);  // (the schedule of construction again)
    n_ = schedule_->samples();
    origin_ = 0;
    period_ = 0;
    caught_ = false;
    early_ = false;
  }
  const State* FirstReference() const noexcept { return &schedule_->x.front(); }
  void Skip(std::int64_t periods) noexcept { period_ += periods; }
  bool caught() const noexcept { return caught_; }
  const State* upcoming() const noexcept {
    if (caught_ || early_) return nullptr;
    const std::int64_t local = period_ - origin_;
    return &schedule_->x[static_cast<std::size_t>(local < n_ ? local : n_)];
  }
  /// The next Begin's period, counted from Reset.
  std::int64_t period() const noexcept { return period_; }

  /// From the next period on, `next` (sample 0 in period `origin`) instead
  /// of the schedule in use, which is returned (null and `next` untouched
  /// when refused: after the catch, or the next period not within `next`'s
  /// samples, origin <= period < origin + samples). The first schedule is
  /// kept for Reset.
  std::shared_ptr<const TrackingSchedule> Switch(std::shared_ptr<const TrackingSchedule>& next,
                                                 std::int64_t origin) noexcept {
    if (caught_ || early_ || !next || period_ < origin || period_ - origin >= next->samples())
      return {};
    std::shared_ptr<const TrackingSchedule> old = std::move(schedule_);
    schedule_ = std::move(next);
    if (!first_) first_ = old;  // the one of construction, held for Reset
    n_ = schedule_->samples();
    origin_ = origin;
    return old;
  }

 private:
  std::shared_ptr<const TrackingSchedule> schedule_;
  std::shared_ptr<const TrackingSchedule> first_;  // after a Switch: the schedule of construction
  Gain K_;
  State x_ref_;
  State region_;
  bool catches_early_;
  std::int64_t n_;
  std::int64_t origin_ = 0;
  std::int64_t period_ = 0;
  bool caught_ = false;
  bool early_ = false;  // caught early: the stationary law from the next Begin
};

}  // namespace cpdip
