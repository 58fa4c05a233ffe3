#pragma once
/// @file
/// The controller's estimators: each kind of estimate of the state from the
/// three encoder readings is one type (docs/estimation.md), all with the one
/// interface below, which control/controller.hpp composes with a law
/// (control/laws.hpp) without a virtual call or an allocation per period.
///
/// An estimator E has, all noexcept and allocation-free:
///
///   static constexpr bool kReadsPositions   false: it reads the measurement's
///                                           full state (the ideal loop), the
///                                           readings are not computed
///   void Reset(y0, y1, y2, const State* ref) the memory at rest on the first
///                                           readings (ref: the law's first
///                                           reference, or null)
///   void Estimate(m, y0, y1, y2, const LawPeriod& p, double* e)
///                                           this period's estimate e[6] from
///                                           the readings y (SI) and the law's
///                                           period p (its reference, or null;
///                                           the schedule it tracks, or null)
///   void Applied(double u_v)                the command the plant got this
///                                           period (what a model predicts with)
///   void Skip(std::int64_t periods)         periods passed without a reading
///   void Rebase(const State& from, const State& to)
///                                           the law's reference of the next
///                                           period changes from `from` to `to`
///                                           (a schedule switched): an estimate
///                                           about the reference stays where it
///                                           is; the others ignore it
///
/// A new kind of estimator is a new type here, one enumerator of
/// EstimatorKind and one line of the Controller's choice of parts.

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <memory>

#include "cpdip/control/derivative_filter.hpp"
#include "cpdip/control/laws.hpp"
#include "cpdip/control/measurement.hpp"
#include "cpdip/core/types.hpp"
#include "cpdip/model/euler_lagrange.hpp"
#include "cpdip/model/rig.hpp"

namespace cpdip {

/// The model-based estimators' constants (control/kalman.hpp designs them;
/// sim/'s EffectiveControllerParams builds them for a configuration). Each
/// period k, with the command u_k-1 the plant got in the last period:
///
///   x_k|k-1 = Ad x_k-1|k-1 + Bd u_k-1             (EKF: one RK4 step of the model)
///   x_k|k   = x_k|k-1 + L (y_k - C x_k|k-1)       C = [I3 0]
///
/// the EKF's gain from its own covariance, propagated with the step's
/// Jacobian (by forward differences) and W, and updated with V (Joseph form);
/// the Kalman filter along the plan's likewise, with the plan's
/// linearisation (PlanKalman).
/// The first period after Reset takes x = [y_0, 0, 0, 0] (at rest, as the
/// filters start), and the EKF's covariance P0.
struct EstimatorModel {
  Eigen::Matrix<double, 6, 6> Ad = Eigen::Matrix<double, 6, 6>::Identity();
  Eigen::Matrix<double, 6, 1> Bd = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Matrix<double, 6, 3> L = Eigen::Matrix<double, 6, 3>::Zero();
  // the EKF's
  std::shared_ptr<const EulerLagrangeModel> model;  ///< the nonlinear model; null: no EKF
  // the EKF's and the Kalman filter's along the plan
  ActuatorParams actuator;  ///< volts to force on the cart
  Eigen::Matrix<double, 6, 6> W = Eigen::Matrix<double, 6, 6>::Zero();   ///< process noise
  Eigen::Matrix3d V = Eigen::Matrix3d::Identity();                       ///< measurement noise
  Eigen::Matrix<double, 6, 6> P0 = Eigen::Matrix<double, 6, 6>::Zero();  ///< the first covariance
};

/// The ideal loop's: the measurement's full state, exactly (a simulated
/// plant only); NaN where a measurement lacks it (the supervisor trips).
class FullStateEstimator {
 public:
  static constexpr bool kReadsPositions = false;
  void Reset(double, double, double, const State*) noexcept {}
  void Rebase(const State&, const State&) noexcept {}
  [[gnu::always_inline]] void Estimate(const Measurement& m, double, double, double,
                                       const LawPeriod&, double* e) const noexcept {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    for (int i = 0; i < 6; ++i) e[i] = m.has_full_state ? m.full_state[i] : nan;
  }
  void Applied(double) noexcept {}
  void Skip(std::int64_t) noexcept {}
};

/// Eq 32's filters on the readings: xh = [y, H(y)] (the paper's).
class RateFilters {
 public:
  static constexpr bool kReadsPositions = true;
  RateFilters(const FilterParams& f, double period_s)
      : x_(f.cart_cutoff_hz, f.damping, period_s),
        th1_(f.link_cutoff_hz, f.damping, period_s),
        th2_(f.link_cutoff_hz, f.damping, period_s) {}
  void Reset(double y0, double y1, double y2, const State*) noexcept {
    x_.Reset(y0);
    th1_.Reset(y1);
    th2_.Reset(y2);
  }
  void Rebase(const State&, const State&) noexcept {}
  /// As if `offset[i] + slope[i] (t - t_next)` had been added to every past
  /// reading i (DerivativeFilter::Shift).
  void Shift(const double* offset, const double* slope_per_s) noexcept {
    x_.Shift(offset[0], slope_per_s[0]);
    th1_.Shift(offset[1], slope_per_s[1]);
    th2_.Shift(offset[2], slope_per_s[2]);
  }
  [[gnu::always_inline]] void Estimate(const Measurement&, double y0, double y1, double y2,
                                       const LawPeriod&, double* e) noexcept {
    e[0] = y0;
    e[1] = y1;
    e[2] = y2;
    e[3] = x_.Step(y0);
    e[4] = th1_.Step(y1);
    e[5] = th2_.Step(y2);
  }
  void Applied(double) noexcept {}
  void Skip(std::int64_t) noexcept {}

 private:
  DerivativeFilter x_, th1_, th2_;
};

/// Eq 32's filters on the tracking error: xh = [y, r_d + H(y - r_y)], r the
/// law's reference of the period (a swing-up's planned state): the filters
/// see a small, slow signal instead of the swing, and their lag with it.
/// Needs a law with a reference in every period (the schedule's).
class ErrorRateFilters {
 public:
  static constexpr bool kReadsPositions = true;
  ErrorRateFilters(const FilterParams& f, double period_s) : filters_(f, period_s) {}
  void Reset(double y0, double y1, double y2, const State* ref) noexcept {
    const State& r = *ref;
    filters_.Reset(y0 - r[0], y1 - r[1], y2 - r[2], nullptr);
  }
  /// The error y - r becomes y - to: the filters' memory shifted by from - to
  /// in the positions and its rates, so that the estimate r_d + H(y - r)
  /// goes on from where it was (the rates' offset enters H as a ramp).
  void Rebase(const State& from, const State& to) noexcept {
    const double offset[3] = {from[0] - to[0], from[1] - to[1], from[2] - to[2]};
    const double slope[3] = {from[3] - to[3], from[4] - to[4], from[5] - to[5]};
    filters_.Shift(offset, slope);
  }
  [[gnu::always_inline]] void Estimate(const Measurement& m, double y0, double y1, double y2,
                                       const LawPeriod& p, double* e) noexcept {
    const State& r = *p.reference;
    double d[6];
    filters_.Estimate(m, y0 - r[0], y1 - r[1], y2 - r[2], LawPeriod{}, d);
    e[0] = y0;
    e[1] = y1;
    e[2] = y2;
    e[3] = r[3] + d[3];
    e[4] = r[4] + d[4];
    e[5] = r[5] + d[5];
  }
  void Applied(double) noexcept {}
  void Skip(std::int64_t) noexcept {}

 private:
  RateFilters filters_;
};

/// The steady-state Kalman filter's numbers (column-major), as the period
/// reads them and as the generated C writes them: Ad, Bd, L, the update's
/// M = (I - L C) Ad and N = (I - L C) Bd, and the stationary law folded into
/// the update, -K (x_k|k - x_ref) = gx x_k-1|k-1 + gy y_k + gu u_k-1 + c
/// (gx = -K M, gy = -K L, gu = -K N, c = K x_ref).
struct KalmanConstants {
  double ad[36] = {}, bd[6] = {}, l[18] = {};
  double m[36] = {}, n[6] = {};
  double gx[6] = {}, gy[3] = {}, gu = 0.0, c = 0.0;
  /// The constants of `e` with the law u = -K (x - x_ref) folded in.
  static KalmanConstants Of(const EstimatorModel& e, const Gain& K, const State& x_ref);
  /// The law folded in again (gx, gy, gu, c from m, l, n): what Of ends
  /// with, and a running loop's retune.
  void Fold(const Gain& K, const State& x_ref) noexcept;
  /// c = K x_ref, summed in index order
  static double FoldedOffset(const Gain& K, const State& x_ref) noexcept {
    double s = 0.0;
    for (int i = 0; i < 6; ++i) s += K[i] * x_ref[i];
    return s;
  }
};

/// Shared by the model-based estimators: the first period after Reset is at
/// rest on the readings, x = [y, 0, 0, 0]; the command the plant got last.
class ModelEstimatorMemory {
 public:
  void Applied(double u_v) noexcept { applied_u_v_ = u_v; }

 protected:
  void Rest(double y0, double y1, double y2) noexcept {
    xh_[0] = y0;
    xh_[1] = y1;
    xh_[2] = y2;
    xh_[3] = xh_[4] = xh_[5] = 0.0;
  }
  void ResetMemory(double y0, double y1, double y2) noexcept {
    Rest(y0, y1, y2);
    applied_u_v_ = 0.0;
    fresh_ = true;
  }
  /// The first period after Reset: e at rest on the readings, true; else false.
  bool Start(double y0, double y1, double y2, double* e) noexcept {
    if (!fresh_) return false;
    fresh_ = false;
    Rest(y0, y1, y2);
    for (int i = 0; i < 6; ++i) e[i] = xh_[i];
    return true;
  }
  double applied_u_v_ = 0.0;  ///< the command the plant got last
  bool fresh_ = true;         ///< the next Estimate is the first
  double xh_[6] = {};         ///< x_k|k
};

/// The steady-state Kalman filter of the sampled upright model.
class SteadyKalman : public ModelEstimatorMemory {
 public:
  static constexpr bool kReadsPositions = true;
  explicit SteadyKalman(const KalmanConstants& k) : k_(k) {}
  void Reset(double y0, double y1, double y2, const State*) noexcept { ResetMemory(y0, y1, y2); }
  void Rebase(const State&, const State&) noexcept {}
  [[gnu::always_inline]] void Estimate(const Measurement&, double y0, double y1, double y2,
                                       const LawPeriod&, double* e) noexcept {
    if (!Start(y0, y1, y2, e)) Update(y0, y1, y2, e);
  }
  void Skip(std::int64_t periods) noexcept;

  /// Takes over from another estimator: `x` its estimate of this period
  /// (x_k|k); the next Estimate updates from there with the command the
  /// plant got.
  void TakeOver(const double* x) noexcept {
    for (int i = 0; i < 6; ++i) xh_[i] = x[i];
    fresh_ = false;
  }
  /// A running loop's change: the constants replaced whole (a redesigned
  /// filter, or the law folded in again), between two periods.
  void SetConstants(const KalmanConstants& k) noexcept { k_ = k; }
  /// The folded law's offset K x_ref (a reference ramp's step).
  void SetOffset(double c) noexcept { k_.c = c; }
  const KalmanConstants& constants() const noexcept { return k_; }
  /// Whether the next Estimate updates (rather than starting at rest): then
  /// FoldedLaw gives the stationary law's command on the update's estimate.
  bool primed() const noexcept { return !fresh_; }
  /// -K (x_k|k - x_ref) with x_k|k's expression substituted, from the last
  /// estimate, the readings and the last command, before the update (its
  /// rounding differs from the law on the estimate's): summed as
  /// (((c + gy y) + (gx x)_0..2) + (gx x)_3..5) + gu u, so that the command
  /// waits on the last command by one product and one sum only.
  [[gnu::always_inline]] double FoldedLaw(double y0, double y1, double y2) const noexcept {
    const KalmanConstants& k = k_;
    const double* x = xh_;
    const double a = ((k.c + k.gy[0] * y0) + k.gy[1] * y1) + k.gy[2] * y2;
    const double b = (k.gx[0] * x[0] + k.gx[1] * x[1]) + k.gx[2] * x[2];
    const double d = (k.gx[3] * x[3] + k.gx[4] * x[4]) + k.gx[5] * x[5];
    return ((a + b) + d) + k.gu * applied_u_v_;
  }
  /// The prediction x_k|k-1 from the last estimate and command, summed as
  /// p_i = ((Bd_i u + Ad_i0 x_0) + Ad_i1 x_1) + ... + Ad_i5 x_5.
  void Predict(double* p) const noexcept {
    const double u = applied_u_v_;
    for (int i = 0; i < 6; ++i) p[i] = k_.bd[i] * u;
    for (int j = 0; j < 6; ++j) {
      const double xj = xh_[j];
      for (int i = 0; i < 6; ++i) p[i] += k_.ad[6 * j + i] * xj;
    }
  }

 private:
  // The update in one matrix product, x_k|k = M x_k-1|k-1 + L y_k + N u_k-1
  // (the prediction folded in), summed as
  //   x_i = ((((L_i0 y0 + L_i1 y1) + L_i2 y2) + ((M_i0 x0 + M_i1 x1) + M_i2 x2))
  //          + ((M_i3 x3 + M_i4 x4) + M_i5 x5)) + N_i u
  // (the generated C sums the same terms in the same order): the chains from
  // one period's estimate and command to the next estimate are then short.
  [[gnu::always_inline]] void Update(double y0, double y1, double y2, double* e) noexcept {
    const double u = applied_u_v_;
    const KalmanConstants& k = k_;
    const double* x = xh_;
    double a[6], b[6];
    for (int i = 0; i < 6; ++i) {
      a[i] = ((k.l[i] * y0 + k.l[6 + i] * y1) + k.l[12 + i] * y2) +
             ((k.m[i] * x[0] + k.m[6 + i] * x[1]) + k.m[12 + i] * x[2]);
    }
    for (int i = 0; i < 6; ++i)
      b[i] = (k.m[18 + i] * x[3] + k.m[24 + i] * x[4]) + k.m[30 + i] * x[5];
    for (int i = 0; i < 6; ++i) e[i] = xh_[i] = (a[i] + b[i]) + k.n[i] * u;
  }
  KalmanConstants k_;
};

/// The extended Kalman filter on the nonlinear (Euler-Lagrange) model.
class ExtendedKalman : public ModelEstimatorMemory {
 public:
  static constexpr bool kReadsPositions = true;
  ExtendedKalman(std::shared_ptr<const EstimatorModel> model, double period_s)
      : model_(std::move(model)), period_s_(period_s), P_(model_->P0) {}
  void Reset(double y0, double y1, double y2, const State*) noexcept {
    ResetMemory(y0, y1, y2);
    P_ = model_->P0;
  }
  void Rebase(const State&, const State&) noexcept {}
  [[gnu::always_inline]] void Estimate(const Measurement&, double y0, double y1, double y2,
                                       const LawPeriod&, double* e) noexcept {
    if (!Start(y0, y1, y2, e)) Update(y0, y1, y2, e);
  }
  void Skip(std::int64_t periods) noexcept;

 private:
  void Update(double y0, double y1, double y2, double* e) noexcept;
  std::shared_ptr<const EstimatorModel> model_;
  double period_s_;
  Eigen::Matrix<double, 6, 6> P_;
};

/// The time-varying Kalman filter along a swing-up's plan ("tvkf",
/// docs/estimation.md). While a schedule is tracked, the prediction into
/// period k+1 is the plan's linearisation about its samples
/// (TrackingSchedule::Phi, Gamma):
///
///   x_k+1|k = x_plan[k+1] + Phi[k] (x_k|k - x_plan[k]) + Gamma[k] (u_k - u_plan[k])
///   P_k+1|k = Phi[k] P_k|k Phi[k]' + W
///
/// and without one (balancing, or from the catch on) the upright model's,
/// x_k+1|k = Ad x_k|k + Bd u_k, P_k+1|k = Ad P Ad' + W; u_k the command the
/// plant got. The update is the EKF's: the gain from P_k+1|k and V, Joseph
/// form. The covariance is propagated each period (no table of gains), so
/// the filter follows a replanned schedule from the period it is switched
/// in, and from the catch on converges to the steady-state filter. The
/// first period after Reset is at rest on the readings with P0.
class PlanKalman : public ModelEstimatorMemory {
 public:
  static constexpr bool kReadsPositions = true;
  explicit PlanKalman(std::shared_ptr<const EstimatorModel> model)
      : model_(std::move(model)), P_(model_->P0) {}
  void Reset(double y0, double y1, double y2, const State*) noexcept {
    ResetMemory(y0, y1, y2);
    P_ = model_->P0;
    along_ = nullptr;
  }
  /// (the prediction into the next period was made in this one, on the
  /// schedule then in use; only a Skip would read that schedule again)
  void Rebase(const State&, const State&) noexcept { along_ = nullptr; }
  [[gnu::always_inline]] void Estimate(const Measurement&, double y0, double y1, double y2,
                                       const LawPeriod& p, double* e) noexcept {
    if (!Start(y0, y1, y2, e)) Update(y0, y1, y2, e);
    Prepare(p.schedule, p.k);
  }
  /// Each skipped period predicted (along the schedule of the last Estimate
  /// while it runs, else on the upright model), at most kMaxSkipPredicted.
  void Skip(std::int64_t periods) noexcept;

 private:
  void Update(double y0, double y1, double y2, double* e) noexcept;
  /// the prediction into the next period, but for the command: from
  /// sample k of `along` (null: the upright model)
  void Prepare(const TrackingSchedule* along, std::int64_t k) noexcept;
  std::shared_ptr<const EstimatorModel> model_;
  Eigen::Matrix<double, 6, 6> P_;   ///< P_k|k
  Eigen::Matrix<double, 6, 6> Pp_;  ///< P_k+1|k
  double a_[6] = {}, g_[6] = {};    ///< x_k+1|k = a + g (u_k - u0)
  double u0_ = 0.0;
  const TrackingSchedule* along_ = nullptr;  ///< the last Prepare's schedule (for Skip)
  std::int64_t k_ = 0;                       ///< and its sample
};

/// Eq 32's filters on the tracking error while a schedule is tracked, then
/// from the catch on the Kalman filter of the upright model ("filters-kalman",
/// docs/estimation.md): the filters need no model through the swing, where a
/// rig a few percent off its model biases a Kalman filter's estimate; the
/// Kalman filter's command is the quieter on the balance. In the first
/// period caught the estimate is still the filters' (about the plan's end,
/// the law's reference then); the steady-state Kalman filter (SteadyKalman,
/// not folded into the law) takes it as its x_k|k and updates from the next
/// period on. `Filters`: ErrorRateFilters, or RateFilters when the schedule
/// filters the readings (TrackingSchedule::filter_tracking_error false).
/// The Controller builds it with a schedule only; without one, "kalman".
template <class Filters>
class FiltersThenKalmanOf {
 public:
  static constexpr bool kReadsPositions = true;
  FiltersThenKalmanOf(const FilterParams& f, double period_s, const KalmanConstants& kalman)
      : filters_(f, period_s), kalman_(kalman) {}
  void Reset(double y0, double y1, double y2, const State* ref) noexcept {
    swinging_ = true;
    filters_.Reset(y0, y1, y2, ref);
    kalman_.Reset(y0, y1, y2, ref);
  }
  void Rebase(const State& from, const State& to) noexcept { filters_.Rebase(from, to); }
  [[gnu::always_inline]] void Estimate(const Measurement& m, double y0, double y1, double y2,
                                       const LawPeriod& p, double* e) noexcept {
    if (p.schedule != nullptr) [[likely]] {  // (the swing: the law tracks a schedule)
      filters_.Estimate(m, y0, y1, y2, p, e);
      return;
    }
    Balance(m, y0, y1, y2, p, e);
  }
  void Applied(double u_v) noexcept { kalman_.Applied(u_v); }
  void Skip(std::int64_t periods) noexcept {
    if (!swinging_) kalman_.Skip(periods);
  }

 private:
  // after the catch (out of the swing's line: the swing's period stays short)
  [[gnu::noinline]] void Balance(const Measurement& m, double y0, double y1, double y2,
                                 const LawPeriod& p, double* e) noexcept {
    if (swinging_) {
      // the first period caught: the filters' estimate, the Kalman filter's start
      swinging_ = false;
      filters_.Estimate(m, y0, y1, y2, p, e);
      kalman_.TakeOver(e);
      return;
    }
    kalman_.Estimate(m, y0, y1, y2, p, e);
  }
  Filters filters_;
  SteadyKalman kalman_;
  bool swinging_ = true;  ///< not yet caught
};
using FiltersThenKalman = FiltersThenKalmanOf<ErrorRateFilters>;
using ReadingFiltersThenKalman = FiltersThenKalmanOf<RateFilters>;

/// The most periods a model-based estimator predicts over in one Skip; past
/// that the estimate stays where it is, and the loop's own checks judge it.
inline constexpr std::int64_t kMaxSkipPredicted = 100;

}  // namespace cpdip
