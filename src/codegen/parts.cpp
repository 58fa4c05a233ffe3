#include "parts.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "cpdip/core/error.hpp"
#include "fixed.hpp"

namespace cpdip::codegen::detail {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// ------------------------------------------------------------ estimators

/// eq 32's filters (cpdip::RateFilters), or on the tracking error
/// (cpdip::ErrorRateFilters): xh = [y, r_d + H(y - r_y)]
class FiltersCode final : public EstimatorCode {
 public:
  explicit FiltersCode(bool on_error) : on_error_(on_error) {}
  std::string Fields(const Context& x) const override {
    return x.Code(
        "  {real} s1[3], s2[3];  /* eq 32 filters' delay states: cart, link 1, link 2 */\n");
  }
  void Constants(const Context& x, const LawCode&, std::string& o) const override {
    const ControllerParams& c = x.c;
    // the filters exactly as the Controller builds them
    const std::array<DerivativeFilter, 3> filters = {
        DerivativeFilter(c.filters.cart_cutoff_hz, c.filters.damping, c.period_s),
        DerivativeFilter(c.filters.link_cutoff_hz, c.filters.damping, c.period_s),
        DerivativeFilter(c.filters.link_cutoff_hz, c.filters.damping, c.period_s)};
    std::array<double, 3> b0{}, b2{}, a1{}, a2{};
    for (int i = 0; i < 3; ++i) {
      b0[i] = filters[i].b0();
      b2[i] = filters[i].b2();
      a1[i] = filters[i].a1();
      a2[i] = filters[i].a2();
    }
    o += fmt::format(
        "/* The estimator (cpdip::{kind}): eq 32's derivative filters\n"
        " * H(s) = Wc^2 s / (s^2 + 2 zeta Wc s + Wc^2), Tustin at Ts\n"
        " * (cart: fc = {cart} Hz; links: fc = {link} Hz; zeta = {zeta}; {rig} [filters] or the "
        "scenario's):\n"
        " * y_k = b0 u_k + s1, s1 = -a1 y_k + s2, s2 = b2 u_k - a2 y_k; per filter: cart, link 1,\n"
        " * link 2. Units: b0, b2 in 1/s; a1, a2 none. */\n",
        fmt::arg("kind", on_error_ ? "ErrorRateFilters, on the tracking error" : "RateFilters"),
        fmt::arg("cart", c.filters.cart_cutoff_hz), fmt::arg("link", c.filters.link_cutoff_hz),
        fmt::arg("zeta", c.filters.damping), fmt::arg("rig", Safe(x.rig)));
    x.Array(o, x.P + "_b0", b0, 3, "b0, 1/s");
    x.Array(o, x.P + "_b2", b2, 3, "b2 = -b0, 1/s");
    x.Array(o, x.P + "_a1", a1, 3, "a1");
    x.Array(o, x.P + "_a2", a2, 3, "a2");
  }
  void Functions(const Context& x, std::string& o) const override {
    o += FixedC("filter", x.P, x.U, x.zero);  // (src/codegen/fixed.c)
  }
  void Reset(const Context& x, const LawCode&, std::string& o) const override {
    o += "  for (i = 0; i < 3; ++i) {\n";
    if (on_error_) {
      o += x.Code("    const {real} y = {P}_position(counts, i) - {P}_plan_x[0][i];\n");
    } else {
      o += x.Code("    const {real} y = {P}_position(counts, i);\n");
    }
    o += x.Code(
        "    /* at rest on y: s1 = s2 = b2 y */\n"
        "    s->s1[i] = s->s2[i] = {P}_b2[i] * y;\n"
        "  }}\n");
  }
  void Estimate(const Context& x, const LawCode& law, std::string& o) const override {
    EstimateOnly(x, o);
    law.Feedback(x, o);
  }
  /// the rates into e[3..5], without the law
  void EstimateOnly(const Context& x, std::string& o) const {
    if (on_error_) {
      o += x.Code(
          "  /* the estimator: the rates on the tracking error (ErrorRateFilters) */\n"
          "  e[3] = r[3] + {P}_filter(s, 0, e[0] - r[0]);\n"
          "  e[4] = r[4] + {P}_filter(s, 1, e[1] - r[1]);\n"
          "  e[5] = r[5] + {P}_filter(s, 2, e[2] - r[2]);\n");
    } else {
      o += x.Code(
          "  /* the estimator: the rates of the readings (RateFilters) */\n"
          "  e[3] = {P}_filter(s, 0, e[0]);\n  e[4] = {P}_filter(s, 1, e[1]);\n"
          "  e[5] = {P}_filter(s, 2, e[2]);\n");
    }
  }
  void Applied(const Context&, std::string&) const override {}

 private:
  bool on_error_;
};

/// the steady-state Kalman filter (cpdip::SteadyKalman), with the
/// stationary law folded into its update when that is the law
class KalmanCode final : public EstimatorCode {
 public:
  std::string Fields(const Context& x) const override {
    return x.Code(
        "  {real} xh[6];        /* the Kalman filter's estimate x_k|k, SI */\n"
        "  {real} applied_u_v;   /* the command the drive got last period, V */\n"
        "  int fresh;         /* the next step is the first after reset */\n");
  }
  void Constants(const Context& x, const LawCode& law, std::string& o) const override {
    // the Controller's own numbers (Controller::LinearOf)
    const Controller::Linear k = Controller::LinearOf(x.c);
    std::array<double, 36> m{};
    std::array<double, 18> lv{};
    std::array<double, 6> n{}, gx{};
    std::array<double, 3> gy{};
    std::copy(k.m, k.m + 36, m.begin());
    std::copy(k.l, k.l + 18, lv.begin());
    std::copy(k.n, k.n + 6, n.begin());
    std::copy(k.gx, k.gx + 6, gx.begin());
    std::copy(k.gy, k.gy + 3, gy.begin());
    o += fmt::format(
        "/* The estimator (cpdip::SteadyKalman): the steady-state Kalman filter of {rig}'s\n"
        " * upright linearisation sampled with a zero-order hold at Ts (control/kalman.hpp;\n"
        " * `cpdip kalman` prints its design): x_k|k = M x_k-1|k-1 + L y_k + N u_k-1,\n"
        " * M = (I - L C) Ad, N = (I - L C) Bd, C = [I3 0], u_k-1 the command the drive got.\n"
        " * Column-major: M[6 j + i] = M(i, j). Units: M and L map SI to SI; N in SI per V. */\n",
        fmt::arg("rig", Safe(x.rig)));
    x.Array(o, x.P + "_kf_m", m, 36, "M = (I - L C) Ad");
    x.Array(o, x.P + "_kf_l", lv, 18, "L, the measurement update's gain");
    x.Array(o, x.P + "_kf_n", n, 6, "N = (I - L C) Bd, per V");
    if (Folds(law)) {
      o +=
          "/* the stationary law on the update, -K (x_k|k - x_ref) = gx x_k-1|k-1 + gy y_k +\n"
          " * gu u_k-1 + c: gx = -K M, gy = -K L, gu = -K N, c = K x_ref (SteadyKalman::FoldedLaw) "
          "*/\n";
      x.Array(o, x.P + "_kf_gx", gx, 6, "gx = -K M, V per SI unit");
      x.Array(o, x.P + "_kf_gy", gy, 3, "gy = -K L, V per m, rad, rad");
      o += x.Code("static const {real} {P}_kf_gu = {v}; /* gu = -K N: {decimal} */\n",
                  fmt::arg("v", x.lit(k.gu)), fmt::arg("decimal", x.lit.Decimal(k.gu)));
      o += x.Code("static const {real} {P}_kf_c = {v}; /* c = K x_ref, V: {decimal} */\n",
                  fmt::arg("v", x.lit(k.c)), fmt::arg("decimal", x.lit.Decimal(k.c)));
    }
  }
  void Functions(const Context&, std::string&) const override {}
  void Reset(const Context& x, const LawCode&, std::string& o) const override {
    o += x.Code(
        "  /* at rest on the readings (the first step takes its own) */\n"
        "  for (i = 0; i < 6; ++i) s->xh[i] = i < 3 ? {P}_position(counts, i) : {zero};\n"
        "  s->applied_u_v = {zero};\n  s->fresh = 1;\n");
  }
  void Estimate(const Context& x, const LawCode& law, std::string& o) const override {
    EstimateOnly(x, law, o);
    if (!Folds(law)) law.Feedback(x, o);
  }
  /// the estimate into e (and, folded, the law's v)
  void EstimateOnly(const Context& x, const LawCode& law, std::string& o) const {
    const bool folds = Folds(law);
    // folded, the law before the update; in the first period on the readings
    const std::string first_law =
        folds ? x.Code(
                    "    for (i = 0; i < 6; ++i) e[i] = s->xh[i];\n"
                    "    /* the law u = -K (xh - x_ref), its terms summed as the C++'s */\n"
                    "    v = {law};\n",
                    fmt::arg("law", LawCode::StationaryExpression(x)))
              : std::string();
    const std::string folded_law =
        folds ? x.Code(
                    "    /* the law folded into the update, before it (SteadyKalman::FoldedLaw) "
                    "*/\n"
                    "    v = ((((({P}_kf_c + {P}_kf_gy[0] * e[0]) + {P}_kf_gy[1] * e[1]) + "
                    "{P}_kf_gy[2] "
                    "* e[2]) +\n"
                    "         (({P}_kf_gx[0] * x[0] + {P}_kf_gx[1] * x[1]) + {P}_kf_gx[2] * x[2])) "
                    "+\n"
                    "         (({P}_kf_gx[3] * x[3] + {P}_kf_gx[4] * x[4]) + {P}_kf_gx[5] * x[5])) "
                    "+\n"
                    "        {P}_kf_gu * u0;\n")
              : std::string();
    o += x.Code(
        "  /* the estimator (SteadyKalman) */\n"
        "  if (s->fresh) {{\n"
        "    /* the first period: at rest on the readings */\n"
        "    s->fresh = 0;\n"
        "    for (i = 0; i < 6; ++i) s->xh[i] = i < 3 ? e[i] : {zero};\n"
        "{first_law}"
        "  }} else {{\n"
        "    {real} a[6], b[6];\n"
        "    const {real} *x = s->xh, u0 = s->applied_u_v;\n"
        "{folded_law}"
        "    /* the update in the C++'s order (SteadyKalman::Update) */\n"
        "    for (i = 0; i < 6; ++i) {{\n"
        "      a[i] = (({P}_kf_l[i] * e[0] + {P}_kf_l[6 + i] * e[1]) + {P}_kf_l[12 + i] * e[2]) +\n"
        "             (({P}_kf_m[i] * x[0] + {P}_kf_m[6 + i] * x[1]) + {P}_kf_m[12 + i] * x[2]);\n"
        "    }}\n"
        "    for (i = 0; i < 6; ++i)\n"
        "      b[i] = ({P}_kf_m[18 + i] * x[3] + {P}_kf_m[24 + i] * x[4]) + {P}_kf_m[30 + i] * "
        "x[5];\n"
        "    for (i = 0; i < 6; ++i) s->xh[i] = (a[i] + b[i]) + {P}_kf_n[i] * u0;\n"
        "  }}\n"
        "  for (i = 0; i < 6; ++i) e[i] = s->xh[i];\n",
        fmt::arg("first_law", first_law), fmt::arg("folded_law", folded_law));
  }
  void Applied(const Context&, std::string& o) const override {
    o += "  /* what the drive got: the next period's prediction (Controller::Applied) */\n"
         "  s->applied_u_v = out->u_v;\n";
  }

 private:
  /// the Controller folds the stationary law alone into the update
  static bool Folds(const LawCode& law) { return law.plan() == nullptr; }
};

/// eq 32's filters through a swing, the steady-state Kalman filter from the
/// catch on (cpdip::FiltersThenKalman): in the first period caught the
/// estimate is still the filters', and the Kalman filter's x_k|k; it
/// updates from the next period on (`fresh`: not yet started)
class FiltersThenKalmanCode final : public EstimatorCode {
 public:
  explicit FiltersThenKalmanCode(bool on_error) : filters_(on_error) {}
  std::string Fields(const Context& x) const override {
    return filters_.Fields(x) + kalman_.Fields(x);
  }
  void Constants(const Context& x, const LawCode& law, std::string& o) const override {
    filters_.Constants(x, law, o);
    kalman_.Constants(x, law, o);
  }
  void Functions(const Context& x, std::string& o) const override { filters_.Functions(x, o); }
  void Reset(const Context& x, const LawCode& law, std::string& o) const override {
    filters_.Reset(x, law, o);
    kalman_.Reset(x, law, o);
  }
  void Estimate(const Context& x, const LawCode& law, std::string& o) const override {
    o += "  if (!s->caught || s->fresh) {\n";
    filters_.EstimateOnly(x, o);
    o += "    if (s->caught) {\n"
         "      /* the first period caught: the Kalman filter starts from the filters'\n"
         "       * estimate (FiltersThenKalman::Balance) */\n"
         "      s->fresh = 0;\n"
         "      for (i = 0; i < 6; ++i) s->xh[i] = e[i];\n"
         "    }\n"
         "  } else {\n";
    kalman_.EstimateOnly(x, law, o);
    o += "  }\n";
    law.Feedback(x, o);
  }
  void Applied(const Context& x, std::string& o) const override { kalman_.Applied(x, o); }

 private:
  FiltersCode filters_;
  KalmanCode kalman_;
};

// ------------------------------------------------------------ laws

/// u = -K (xh - x_ref) + d_k (cpdip::StationaryLaw)
class StationaryCode final : public LawCode {
 public:
  const TrackingSchedule* plan() const override { return nullptr; }
  void Constants(const Context& x, std::string& o) const override {
    const TestSignal& d = x.c.test_signal;
    if (d.impulse_amplitude_v == 0.0) return;
    const TestSignal::Periods sig = d.InPeriods(x.c.period_s);
    o += fmt::format(
        "/* the test signal (Fig 8): {v} V added to the command for periods k (from reset) with\n"
        " * k >= start and (k - start) mod period < width; the scenario's [disturbance]\n"
        " * impulse (start {start} s, period {period} s, width {width} s) rounded to whole "
        "periods, as the\n"
        " * C++ Controller counts them */\n",
        fmt::arg("v", d.impulse_amplitude_v), fmt::arg("start", d.impulse_start_s),
        fmt::arg("period", d.impulse_period_s), fmt::arg("width", d.impulse_width_s));
    o += x.Code("static const {real} {P}_impulse_v = {v}; /* {decimal} */\n",
                fmt::arg("v", x.lit(d.impulse_amplitude_v)),
                fmt::arg("decimal", x.lit.Decimal(d.impulse_amplitude_v)));
    o += x.Code(
        "static const int64_t {P}_impulse_start = {start}, {P}_impulse_period = {period}, "
        "{P}_impulse_width = {width};\n",
        fmt::arg("start", sig.start), fmt::arg("period", sig.period), fmt::arg("width", sig.width));
  }
  void Begin(const Context&, std::string& o) const override {
    o += "  const uint64_t k = s->period; /* the period's index since reset */\n"
         "  ++s->period;\n";
  }
  void Feedback(const Context& x, std::string& o) const override {
    o += "  /* the law u = -K (xh - x_ref), its terms summed as the C++ sums them */\n";
    o += fmt::format("  v = {law};\n", fmt::arg("law", StationaryExpression(x)));
  }
  void WithSignal(const Context& x, std::string& o) const override {
    if (x.c.test_signal.impulse_amplitude_v != 0.0) {
      o += x.Code(
          "  /* plus the test signal (0 V outside its impulses: the sum as the C++'s) */\n"
          "  v = v + (((int64_t)k >= {P}_impulse_start &&\n"
          "            ((int64_t)k - {P}_impulse_start) % {P}_impulse_period < {P}_impulse_width)\n"
          "               ? {P}_impulse_v\n"
          "               : {zero});\n");
    } else {
      o += x.Code("  v = v + {zero}; /* no test signal: 0 V (as the C++'s sum) */\n");
      o += "  (void)k;\n";
    }
    o += "  out->planned = 0;\n";
  }
};

/// a schedule, then the stationary law (cpdip::ScheduleLaw)
class ScheduleCode final : public LawCode {
 public:
  explicit ScheduleCode(const TrackingSchedule& plan) : plan_(plan) {}
  const TrackingSchedule* plan() const override { return &plan_; }
  void Constants(const Context& x, std::string& o) const override {
    const int n = plan_.samples();
    std::array<double, 6> bound{};
    for (int i = 0; i < 6; ++i) bound[i] = x.limits.tracking_error[i];
    o += "/* a swing-up's tracking error bounds, per coordinate, SI (the scenario's) */\n";
    bool any = false;
    for (const double b : bound) any = any || b < kInf;
    if (any) {
      o += x.Code("static const {real} {P}_tracking_bound[6] = {{");
      for (int i = 0; i < 6; ++i) {
        // an absent bound is none: the largest finite value stands for it
        o += fmt::format("{}{}", i ? ", " : "",
                         bound[i] < kInf ? x.lit(bound[i])
                                         : (x.dbl ? std::string("0x1.fffffffffffffp+1023")
                                                  : std::string("0x1.fffffep+127f")));
      }
      o += "};\n";
    }
    o += x.Code(
        "/* The law (cpdip::ScheduleLaw): the swing-up's plan (swingup::PlanSwingup, its rig,\n"
        " * sampled at Ts) and the time-varying LQR along it: period k < {U}_PLAN_SAMPLES gives\n"
        " * u_k = plan_u[k] - plan_K[k] (xh_k - plan_x[k]); plan_x has one state more (where\n"
        " * the plan ends: the filters' reference once caught). Rates estimated {rates}. */\n",
        fmt::arg("rates", plan_.filter_tracking_error
                              ? "on the tracking error, plan_xd + H(y - plan_y)"
                              : "by eq 32's filters on the readings"));
    o += x.Code("static const {real} {P}_plan_x[{U}_PLAN_SAMPLES + 1][6] = {{\n");
    for (int k = 0; k <= n; ++k) {
      o += "  {";
      for (int i = 0; i < 6; ++i) o += (i ? ", " : "") + x.lit(plan_.x[k][i]);
      o += k < n ? "},\n" : "}\n";
    }
    o += "};\n";
    o += x.Code("/* V */\nstatic const {real} {P}_plan_u[{U}_PLAN_SAMPLES] = {{\n");
    for (int k = 0; k < n; ++k) o += "  " + x.lit(plan_.u[k]) + (k + 1 < n ? ",\n" : "\n");
    o += "};\n";
    o += x.Code("/* V per SI unit */\nstatic const {real} {P}_plan_K[{U}_PLAN_SAMPLES][6] = {{\n");
    for (int k = 0; k < n; ++k) {
      o += "  {";
      for (int i = 0; i < 6; ++i) o += (i ? ", " : "") + x.lit(plan_.K[k][i]);
      o += k + 1 < n ? "},\n" : "}\n";
    }
    o += "};\n";
  }
  void Begin(const Context& x, std::string& o) const override {
    o += x.Code(
        "  /* the period's sample of the plan; from its end on, its last state and the law */\n"
        "  const uint64_t n = {U}_PLAN_SAMPLES;\n"
        "  const uint64_t k = s->period < n ? s->period : n;\n"
        "  const {real} *r = {P}_plan_x[k];\n"
        "  s->caught = k >= n;\n"
        "  if (s->period <= n) ++s->period;\n");
  }
  void Feedback(const Context& x, std::string& o) const override {
    o += x.Code(
        "  out->planned = 0;\n"
        "  if (s->caught) {{\n"
        "    /* the law that catches, u = -K (xh - x_ref): even and odd terms as the C++ */\n"
        "    v = {law};\n"
        "  }} else {{\n"
        "    const {real} *K = {P}_plan_K[k];\n"
        "    v = {P}_plan_u[k] - (((K[4] * (e[4] - r[4]) + K[2] * (e[2] - r[2])) +\n"
        "                         K[0] * (e[0] - r[0])) +\n"
        "                        ((K[5] * (e[5] - r[5]) + K[3] * (e[3] - r[3])) +\n"
        "                         K[1] * (e[1] - r[1])));\n"
        "    out->planned = r;\n"
        "  }}\n",
        fmt::arg("law", StationaryExpression(x)));
  }
  void WithSignal(const Context&, std::string&) const override {}

 private:
  const TrackingSchedule& plan_;
};

}  // namespace

std::string LawCode::StationaryExpression(const Context& x) {
  return x.Code(
      "-((({P}_K[4] * (e[4] - {P}_x_ref[4]) + {P}_K[2] * (e[2] - {P}_x_ref[2])) +\n"
      "          {P}_K[0] * (e[0] - {P}_x_ref[0])) +\n"
      "         (({P}_K[5] * (e[5] - {P}_x_ref[5]) + {P}_K[3] * (e[3] - {P}_x_ref[3])) +\n"
      "          {P}_K[1] * (e[1] - {P}_x_ref[1])))");
}

std::unique_ptr<EstimatorCode> EstimatorCodeFor(const ControllerParams& c) {
  if (c.full_state) {
    throw InputError(
        "codegen: the scenario's controller is the ideal full-state loop (ideal = true): it "
        "reads no encoders, so there is no controller for a board; expected a scenario with "
        "the rig's sensors");
  }
  switch (c.estimator) {
    case EstimatorKind::kFilters:
      return std::make_unique<FiltersCode>(c.tracking && c.tracking->filter_tracking_error);
    case EstimatorKind::kKalman:
      return std::make_unique<KalmanCode>();
    case EstimatorKind::kExtendedKalman:
      break;
    case EstimatorKind::kFiltersThenKalman:
      if (!c.tracking) return std::make_unique<KalmanCode>();  // (the Controller's choice too)
      return std::make_unique<FiltersThenKalmanCode>(c.tracking->filter_tracking_error);
    case EstimatorKind::kPlanKalman:
      throw InputError(
          "codegen: the tvkf estimator is not generated: it needs the plan's linearisation, "
          "42 numbers a period (1.7 MB for a 5 s plan in double, past a board's flash), and a 6x6 "
          "covariance update each period; expected --estimator filters (on the tracking error) "
          "or kalman");
  }
  throw InputError(
      "codegen: the ekf estimator is not generated: it needs sin and cos (the generated code "
      "has no libm) and a 6x6 covariance update each period; expected --estimator filters or "
      "kalman");
}

std::unique_ptr<LawCode> LawCodeFor(const ControllerParams& c) {
  if (c.tracking && (c.catch_region.array() > 0.0).any()) {
    throw InputError(
        "codegen: [swingup] early_catch = true is not generated yet (the hand-over shifts the "
        "filters on the tracking error, which the generated filters cannot); expected "
        "early_catch = false, the catch at the plan's end");
  }
  if (c.test_signal.excitation) {
    throw InputError(fmt::format(
        "codegen: an [excitation] is not generated: its {} samples ({} s at {} s) are a table "
        "past a board's flash, and identification excites from the host (`cpdip run` against "
        "the board as a network plant); expected a scenario without [excitation]",
        c.test_signal.excitation->v.size(), c.test_signal.excitation->spec.duration_s, c.period_s));
  }
  if (c.tracking) return std::make_unique<ScheduleCode>(*c.tracking);
  return std::make_unique<StationaryCode>();
}

}  // namespace cpdip::codegen::detail
