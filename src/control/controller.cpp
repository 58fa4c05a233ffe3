#include "cpdip/control/controller.hpp"

#include <fmt/format.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>

#include "cpdip/core/error.hpp"

namespace cpdip {

DerivativeFilter::DerivativeFilter(double cutoff_hz, double damping, double period_s)
    : period_s_(period_s) {
  if (!(cutoff_hz > 0.0) || !(damping > 0.0) || !(period_s > 0.0) || !std::isfinite(cutoff_hz) ||
      !std::isfinite(damping) || !std::isfinite(period_s)) {
    throw InputError(fmt::format(
        "derivative filter: cutoff {} Hz, damping {}, period {} s: expected finite values > 0",
        cutoff_hz, damping, period_s));
  }
  if (cutoff_hz >= 0.5 / period_s) {
    throw InputError(fmt::format(
        "derivative filter: cutoff {} Hz is at or above the Nyquist frequency {} Hz of the "
        "{} s sample period",
        cutoff_hz, 0.5 / period_s, period_s));
  }
  const double w = 2.0 * std::numbers::pi * cutoff_hz, k = 2.0 / period_s;
  // (K^2 + 2 zeta W K + W^2) + 2 (W^2 - K^2) z^-1 + (K^2 - 2 zeta W K + W^2) z^-2
  const double a0 = k * k + 2.0 * damping * w * k + w * w;
  b0_ = w * w * k / a0;
  b2_ = -b0_;
  a1_ = 2.0 * (w * w - k * k) / a0;
  a2_ = (k * k - 2.0 * damping * w * k + w * w) / a0;
}

std::complex<double> DerivativeFilter::Response(double w) const {
  const std::complex<double> zi = std::exp(std::complex<double>(0.0, -w * period_s_));  // z^-1
  return b0_ * (1.0 - zi * zi) / (1.0 + a1_ * zi + a2_ * zi * zi);
}

ControllerParams ControllerParams::FromRig(const Rig& rig) {
  ControllerParams p;
  p.filters = rig.filters;
  p.max_voltage_v = rig.actuator.max_voltage_v;
  const EncoderParams& e = rig.encoders;
  const double x4 = e.quadrature ? 4.0 : 1.0;
  p.resolution << e.cart_travel_per_rev_m / (static_cast<double>(e.cart_counts_per_rev) * x4),
      2.0 * std::numbers::pi / (static_cast<double>(e.link1_counts_per_rev) * x4),
      2.0 * std::numbers::pi / (static_cast<double>(e.link2_counts_per_rev) * x4);
  const std::array<double, 3> zero = e.ZeroCounts();
  p.zero_counts << zero[0], zero[1], zero[2];
  return p;
}

void TrackingSchedule::Validate(double controller_period_s) const {
  const std::size_t n = u.size();
  if (n == 0 || K.size() != n || x.size() != n + 1) {
    throw InputError(fmt::format(
        "controller: tracking schedule with {} commands, {} gains and {} states: expected at "
        "least one command, as many gains and one state more",
        n, K.size(), x.size()));
  }
  if (period_s != controller_period_s) {
    throw InputError(
        fmt::format("controller: tracking schedule sampled every {} s, the controller every {} s: "
                    "expected the same period",
                    period_s, controller_period_s));
  }
  if (Phi.size() != Gamma.size() || (!Phi.empty() && Phi.size() != n)) {
    throw InputError(fmt::format(
        "controller: tracking schedule with {} commands, {} Phi and {} Gamma: expected as many "
        "of each as commands, or none",
        n, Phi.size(), Gamma.size()));
  }
  for (std::size_t k = 0; k < Phi.size(); ++k) {
    if (!Phi[k].allFinite() || !Gamma[k].allFinite()) {
      throw InputError(fmt::format(
          "controller: tracking schedule sample {}: expected a finite linearisation", k));
    }
  }
  for (std::size_t k = 0; k <= n; ++k) {
    if (!x[k].allFinite() || (k < n && (!std::isfinite(u[k]) || !K[k].allFinite()))) {
      throw InputError(
          fmt::format("controller: tracking schedule sample {}: expected finite numbers", k));
    }
  }
}

void ControllerParams::Validate() const {
  if (!K.allFinite() || !x_ref.allFinite()) {
    throw InputError("controller: the gain K and the reference x_ref must be finite");
  }
  if (!(period_s > 0.0) || !(period_s <= 1.0)) {
    throw InputError(fmt::format(
        "controller: sample period {} s: expected a finite period > 0 and <= 1 s", period_s));
  }
  if (!(max_voltage_v > 0.0)) {
    throw InputError(
        fmt::format("controller: max voltage {} V: expected > 0 V (inf: no limit)", max_voltage_v));
  }
  if (!(max_slew_v_per_s > 0.0)) {
    throw InputError(fmt::format("controller: slew limit {} V/s: expected > 0 V/s (inf: no limit)",
                                 max_slew_v_per_s));
  }
  if (!(resolution.array() > 0.0).all() || !resolution.allFinite()) {
    throw InputError("controller: encoder resolutions must be finite and > 0");
  }
  if (!zero_counts.allFinite() || zero_counts != zero_counts.array().round().matrix()) {
    throw InputError("controller: the encoders' zero counts must be whole numbers");
  }
  const TestSignal& d = test_signal;
  if (!std::isfinite(d.impulse_amplitude_v) || !(d.impulse_period_s > 0.0) ||
      !std::isfinite(d.impulse_period_s) || !(d.impulse_width_s >= 0.0) ||
      !std::isfinite(d.impulse_width_s) || !std::isfinite(d.impulse_start_s)) {
    throw InputError(
        "controller: test signal: amplitude and start must be finite, period > 0, width >= 0");
  }
  if (tracking) tracking->Validate(period_s);
  if (!catch_region.allFinite() || (catch_region.array() < 0.0).any()) {
    throw InputError("controller: the early catch's half-widths must be finite and >= 0 (0: none)");
  }
  if (full_state) return;  // no filters or estimator to check
  if (estimator != EstimatorKind::kFilters) {
    const EstimatorModel* e = estimator_model.get();
    if (e == nullptr) {
      throw InputError(fmt::format(
          "controller: the {} estimator needs its model (Ad, Bd, L): expected estimator_model set",
          ToString(estimator)));
    }
    if (!e->Ad.allFinite() || !e->Bd.allFinite() || !e->L.allFinite()) {
      throw InputError(fmt::format("controller: the {} estimator's Ad, Bd and L must be finite",
                                   ToString(estimator)));
    }
    if (estimator == EstimatorKind::kExtendedKalman &&
        (e->model == nullptr || !e->W.allFinite() || !e->V.allFinite() || !e->P0.allFinite())) {
      throw InputError(
          "controller: the ekf estimator needs the nonlinear model and finite W, V and P0");
    }
    if (estimator == EstimatorKind::kPlanKalman) {
      if (!e->W.allFinite() || !e->V.allFinite() || !e->P0.allFinite()) {
        throw InputError("controller: the tvkf estimator needs finite W, V and P0");
      }
      if (tracking && tracking->Phi.empty()) {
        throw InputError(
            "controller: the tvkf estimator needs the schedule's linearisation (Phi, Gamma: "
            "swingup::TrackPlan keeps it)");
      }
    }
    if (estimator != EstimatorKind::kFiltersThenKalman) return;  // the filters are not used
  }
  const double nyquist = 0.5 / period_s;
  const auto cutoff = [&](double fc, const char* which, const char* subject) {
    if (!(fc > 0.0) || !std::isfinite(fc)) {
      throw InputError(
          fmt::format("controller: {} filter cutoff {} Hz: expected a finite value > 0", which, fc),
          subject);
    }
    if (fc >= nyquist) {
      throw InputError(
          fmt::format(
              "controller: {} filter cutoff {} Hz is at or above the Nyquist frequency {} Hz of "
              "the {} s sample period: expected a cutoff below it (or a shorter period)",
              which, fc, nyquist, period_s),
          subject);
    }
  };
  cutoff(filters.cart_cutoff_hz, "cart", "filters.cart_cutoff_hz");
  cutoff(filters.link_cutoff_hz, "link", "filters.link_cutoff_hz");
  if (!(filters.damping > 0.0) || !std::isfinite(filters.damping)) {
    throw InputError(
        fmt::format("controller: filter damping {}: expected a finite value > 0", filters.damping),
        "filters.damping");
  }
}

namespace {
const ControllerParams& Validated(const ControllerParams& p) {
  p.Validate();
  return p;
}

// the parameters' choice of parts: one line per kind
Controller::Estimator MakeEstimator(const ControllerParams& p) {
  using E = Controller::Estimator;
  if (p.full_state) return E(std::in_place_type<FullStateEstimator>);
  switch (p.estimator) {
    case EstimatorKind::kFilters:
      if (p.tracking && p.tracking->filter_tracking_error) {
        return E(std::in_place_type<ErrorRateFilters>, p.filters, p.period_s);
      }
      return E(std::in_place_type<RateFilters>, p.filters, p.period_s);
    case EstimatorKind::kKalman:
      return E(std::in_place_type<SteadyKalman>, Controller::LinearOf(p));
    case EstimatorKind::kExtendedKalman:
      return E(std::in_place_type<ExtendedKalman>, p.estimator_model, p.period_s);
    case EstimatorKind::kPlanKalman:
      return E(std::in_place_type<PlanKalman>, p.estimator_model);
    case EstimatorKind::kFiltersThenKalman:
      // without a schedule: the Kalman filter alone (folded into a stationary law)
      if (!p.tracking) return E(std::in_place_type<SteadyKalman>, Controller::LinearOf(p));
      if (!p.tracking->filter_tracking_error) {
        return E(std::in_place_type<ReadingFiltersThenKalman>, p.filters, p.period_s,
                 Controller::LinearOf(p));
      }
      return E(std::in_place_type<FiltersThenKalman>, p.filters, p.period_s,
               Controller::LinearOf(p));
  }
  throw InputError("controller: unknown estimator kind");
}

Controller::LawPart MakeLaw(const ControllerParams& p) {
  using L = Controller::LawPart;
  if (p.tracking) {
    return L(std::in_place_type<ScheduleLaw>, p.tracking, p.K, p.x_ref, p.catch_region);
  }
  return L(std::in_place_type<StationaryLaw>, p.K, p.x_ref, p.test_signal, p.period_s);
}
}  // namespace

std::string_view ToString(EstimatorKind kind) {
  switch (kind) {
    case EstimatorKind::kFilters:
      return "filters";
    case EstimatorKind::kKalman:
      return "kalman";
    case EstimatorKind::kExtendedKalman:
      return "ekf";
    case EstimatorKind::kPlanKalman:
      return "tvkf";
    case EstimatorKind::kFiltersThenKalman:
      return "filters-kalman";
  }
  return "?";
}

std::optional<EstimatorKind> ParseEstimatorKind(std::string_view name) {
  for (EstimatorKind k :
       {EstimatorKind::kFilters, EstimatorKind::kKalman, EstimatorKind::kExtendedKalman,
        EstimatorKind::kPlanKalman, EstimatorKind::kFiltersThenKalman}) {
    if (name == ToString(k)) return k;
  }
  return std::nullopt;
}

KalmanConstants KalmanConstants::Of(const EstimatorModel& e, const Gain& K, const State& x_ref) {
  KalmanConstants l;
  for (int j = 0; j < 6; ++j) {
    for (int i = 0; i < 6; ++i) l.ad[6 * j + i] = e.Ad(i, j);
  }
  for (int i = 0; i < 6; ++i) l.bd[i] = e.Bd[i];
  for (int j = 0; j < 3; ++j) {
    for (int i = 0; i < 6; ++i) l.l[6 * j + i] = e.L(i, j);
  }
  Eigen::Matrix<double, 6, 6> ILC = Eigen::Matrix<double, 6, 6>::Identity();
  ILC.leftCols<3>() -= e.L;
  const Eigen::Matrix<double, 6, 6> M = ILC * e.Ad;
  const Eigen::Matrix<double, 6, 1> N = ILC * e.Bd;
  for (int j = 0; j < 6; ++j) {
    for (int i = 0; i < 6; ++i) l.m[6 * j + i] = M(i, j);
  }
  for (int i = 0; i < 6; ++i) l.n[i] = N[i];
  l.Fold(K, x_ref);
  return l;
}

void KalmanConstants::Fold(const Gain& K, const State& x_ref) noexcept {
  // gx = -K M, gy = -K L, gu = -K N, c = K x_ref, each sum in index order
  for (int j = 0; j < 6; ++j) {
    double s = 0.0;
    for (int i = 0; i < 6; ++i) s += K[i] * m[6 * j + i];
    gx[j] = -s;
  }
  for (int j = 0; j < 3; ++j) {
    double s = 0.0;
    for (int i = 0; i < 6; ++i) s += K[i] * l[6 * j + i];
    gy[j] = -s;
  }
  double s = 0.0;
  for (int i = 0; i < 6; ++i) s += K[i] * n[i];
  gu = -s;
  c = FoldedOffset(K, x_ref);
}

Controller::Linear Controller::LinearOf(const ControllerParams& p) {
  if (p.estimator_model == nullptr) return {};
  return KalmanConstants::Of(*p.estimator_model, p.K, p.x_ref);
}

namespace {
// the EKF's prediction: one classical RK4 step of the model over the period
// under the held command, the drive's force evaluated at each stage (the
// speed mode's depends on the cart's speed)
State EkfStep(const EstimatorModel& e, const State& x, double u, double h) noexcept {
  const auto f = [&](const State& s) { return e.model->Derivative(s, e.actuator.Force(u, s[3])); };
  const State k1 = f(x);
  const State k2 = f(x + 0.5 * h * k1);
  const State k3 = f(x + 0.5 * h * k2);
  const State k4 = f(x + h * k3);
  return x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
}
}  // namespace

namespace {
// The measurement update of the filters that carry their covariance (the
// EKF, the Kalman filter along a plan): from the prediction xp and its
// covariance Pp, the gain Pp C^T (C Pp C^T + V)^-1 (C = [I3 0], S
// symmetric positive definite: Cholesky), the estimate into xh and out, P
// in Joseph form. A reading the model cannot follow gives NaN (the
// supervisor trips on the non-finite estimate) and leaves P as it was.
void CovarianceUpdate(const State& xp, const Eigen::Matrix<double, 6, 6>& Pp,
                      const Eigen::Matrix3d& V, double y0, double y1, double y2,
                      Eigen::Matrix<double, 6, 6>& P, double* xh, double* out) noexcept {
  using Matrix6 = Eigen::Matrix<double, 6, 6>;
  const Eigen::Matrix3d S = Pp.topLeftCorner<3, 3>() + V;
  const Eigen::LLT<Eigen::Matrix3d> llt(S);
  const Eigen::Matrix<double, 6, 3> K = llt.solve(Pp.leftCols<3>().transpose()).transpose();
  const Eigen::Vector3d r(y0 - xp[0], y1 - xp[1], y2 - xp[2]);
  State xn = xp + K * r;
  Matrix6 IKC = Matrix6::Identity();
  IKC.leftCols<3>() -= K;
  Matrix6 Pn = IKC * Pp * IKC.transpose() + K * V * K.transpose();  // Joseph form
  Pn = 0.5 * (Pn + Pn.transpose()).eval();
  if (llt.info() != Eigen::Success || !xn.allFinite() || !Pn.allFinite()) {
    xn.setConstant(std::numeric_limits<double>::quiet_NaN());
  } else {
    P = Pn;
  }
  for (int i = 0; i < 6; ++i) xh[i] = out[i] = xn[i];
}
}  // namespace

void ExtendedKalman::Update(double y0, double y1, double y2, double* out) noexcept {
  using Matrix6 = Eigen::Matrix<double, 6, 6>;
  const EstimatorModel& e = *model_;
  const double u = applied_u_v_, h = period_s_;
  const State x = Eigen::Map<const State>(xh_);
  const State xp = EkfStep(e, x, u, h);
  // the step's Jacobian by forward differences (steps ~1e-7 of each
  // coordinate: the truncation and the round-off then both near 1e-8 of F)
  Matrix6 F;
  for (int j = 0; j < 6; ++j) {
    const double d = 1e-7 * std::max(1.0, std::abs(x[j]));
    State xj = x;
    xj[j] += d;
    F.col(j) = (EkfStep(e, xj, u, h) - xp) / d;
  }
  CovarianceUpdate(xp, F * P_ * F.transpose() + e.W, e.V, y0, y1, y2, P_, xh_, out);
}

void SteadyKalman::Skip(std::int64_t periods) noexcept {
  if (fresh_) return;
  const std::int64_t n = std::min(periods, kMaxSkipPredicted);
  for (std::int64_t k = 0; k < n; ++k) {
    double p[6];
    Predict(p);
    for (int i = 0; i < 6; ++i) xh_[i] = p[i];
  }
}

void ExtendedKalman::Skip(std::int64_t periods) noexcept {
  if (fresh_) return;
  const std::int64_t n = std::min(periods, kMaxSkipPredicted);
  for (std::int64_t k = 0; k < n; ++k) {
    const State x = Eigen::Map<const State>(xh_);
    const State xp = EkfStep(*model_, x, applied_u_v_, period_s_);
    for (int i = 0; i < 6; ++i) xh_[i] = xp[i];
    P_ += model_->W;  // (the Jacobian's growth left out: the skip is short)
  }
}

void PlanKalman::Prepare(const TrackingSchedule* along, std::int64_t k) noexcept {
  const EstimatorModel& m = *model_;
  const Eigen::Map<const State> x(xh_);
  along_ = along;
  k_ = k;
  if (along != nullptr) {
    const auto j = static_cast<std::size_t>(k);
    const Matrix6& Phi = along->Phi[j];
    const State a = along->x[j + 1] + Phi * (x - along->x[j]);
    for (int i = 0; i < 6; ++i) {
      a_[i] = a[i];
      g_[i] = along->Gamma[j][i];
    }
    u0_ = along->u[j];
    Pp_.noalias() = Phi * P_ * Phi.transpose();
  } else {
    const State a = m.Ad * x;
    for (int i = 0; i < 6; ++i) {
      a_[i] = a[i];
      g_[i] = m.Bd[i];
    }
    u0_ = 0.0;
    Pp_.noalias() = m.Ad * P_ * m.Ad.transpose();
  }
  Pp_ += m.W;
}

void PlanKalman::Update(double y0, double y1, double y2, double* out) noexcept {
  const EstimatorModel& m = *model_;
  const double du = applied_u_v_ - u0_;
  State xp;
  for (int i = 0; i < 6; ++i) xp[i] = a_[i] + g_[i] * du;
  CovarianceUpdate(xp, Pp_, m.V, y0, y1, y2, P_, xh_, out);
}

void PlanKalman::Skip(std::int64_t periods) noexcept {
  if (fresh_) return;
  const std::int64_t n = std::min(periods, kMaxSkipPredicted);
  for (std::int64_t j = 0; j < n; ++j) {
    const double du = applied_u_v_ - u0_;
    for (int i = 0; i < 6; ++i) xh_[i] = a_[i] + g_[i] * du;
    P_ = Pp_;
    const TrackingSchedule* along = along_;
    const std::int64_t k = k_ + 1;
    Prepare(along != nullptr && k < along->samples() ? along : nullptr, k);
  }
}

void Controller::Skip(std::int64_t periods) noexcept {
  if (periods <= 0) return;
  std::visit([periods](auto& law) { law.Skip(periods); }, law_);
  std::visit([periods](auto& e) { e.Skip(periods); }, estimator_);
}

std::shared_ptr<const TrackingSchedule> Controller::SwitchSchedule(
    std::shared_ptr<const TrackingSchedule>& next, std::int64_t origin) noexcept {
  ScheduleLaw* law = std::get_if<ScheduleLaw>(&law_);
  if (law == nullptr || law->upcoming() == nullptr) return {};  // (none, or caught)
  // the next period's reference before and after the switch (the law refuses
  // one outside `next`)
  const State from = *law->upcoming();
  std::shared_ptr<const TrackingSchedule> old = law->Switch(next, origin);
  if (old) std::visit([&](auto& e) { e.Rebase(from, *law->upcoming()); }, estimator_);
  return old;
}

Controller::Controller(const ControllerParams& params)
    : params_(Validated(params)),
      estimator_(MakeEstimator(params_)),
      law_(MakeLaw(params_)),
      slew_step_v_(params_.max_slew_v_per_s < std::numeric_limits<double>::infinity()
                       ? params_.max_slew_v_per_s * params_.period_s
                       : std::numeric_limits<double>::infinity()) {}

void Controller::Retune(const LawTuning& t) noexcept {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  slew_step_v_ = t.slew_v_per_s < kInf ? t.slew_v_per_s * params_.period_s : kInf;
  if (StationaryLaw* law = std::get_if<StationaryLaw>(&law_)) {
    if (t.transfer_step_v < kInf) {
      // the old law, for the next Step's offset (a transfer under way: its
      // offset now is added on, as the command the old law would give)
      if (!bump_pending_) {
        bump_K_ = law->K();
        bump_ref_ = t.x_ref;  // (the reference in effect: Retune is given it)
        if (!bump_active_) bump_v_ = 0.0;
      }
      bump_pending_ = true;
      bump_active_ = true;
      bump_step_v_ = std::min(t.transfer_step_v, slew_step_v_);
    } else {
      bump_active_ = bump_pending_ = false;
    }
    law->Retune(t.K, t.x_ref, t.test_amplitude_v);
  }
  if (SteadyKalman* e = std::get_if<SteadyKalman>(&estimator_)) {
    KalmanConstants k = t.kalman != nullptr ? *t.kalman : e->constants();
    k.Fold(t.K, t.x_ref);  // (the sums KalmanConstants::Of ends with)
    e->SetConstants(k);
  }
}

void Controller::SetReference(const State& x_ref) noexcept {
  StationaryLaw* law = std::get_if<StationaryLaw>(&law_);
  if (law == nullptr) return;
  law->SetReference(x_ref);
  if (SteadyKalman* e = std::get_if<SteadyKalman>(&estimator_)) {
    e->SetOffset(KalmanConstants::FoldedOffset(law->K(), x_ref));
  }
}

}  // namespace cpdip
