#include "cpdip/ident/pendulum_fit.hpp"

#include <fmt/format.h>

#include <Eigen/Core>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <nlopt.hpp>
#include <numbers>
#include <optional>

#include "cpdip/core/error.hpp"
#include "cpdip/numerics/dopri.hpp"
#include "cpdip/plant/sensors.hpp"

namespace cpdip {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kZ95 = 1.959963984540054;  // the normal distribution's 97.5% quantile

// Passes through hanging (theta = 0), with hysteresis so that noise near zero
// cannot count twice: a pass counts once the angle has been beyond
// +-0.1 x its largest magnitude on the other side. Times are interpolated
// linearly between the samples on either side of zero.
std::vector<double> ZeroCrossings(const SwingRecord& r) {
  double peak = 0.0;
  for (double th : r.theta_rad) peak = std::max(peak, std::abs(th));
  const double band = 0.1 * peak;
  std::vector<double> times;
  if (!(peak > 0.0)) return times;
  int side = 0;  // -1 or +1 once the angle has left the band
  for (std::size_t i = 0; i < r.theta_rad.size(); ++i) {
    const double th = r.theta_rad[i];
    if (side == 0) {
      if (std::abs(th) > band) side = th > 0.0 ? 1 : -1;
      continue;
    }
    if ((side > 0 && th <= 0.0) || (side < 0 && th >= 0.0)) {
      // the sign changed between samples i - 1 and i (i > 0: side was set earlier)
      const double a = r.theta_rad[i - 1], frac = a == th ? 0.0 : a / (a - th);
      times.push_back(r.t0_s + (static_cast<double>(i - 1) + frac) * r.period_s);
      side = 0;  // re-arms once beyond the band on the new side
      if (std::abs(th) > band) side = th > 0.0 ? 1 : -1;
    }
  }
  return times;
}

struct Guess {
  double omega_n, beta, theta0, omega0;
};

// The frequency-based first guess. Half-cycle j between passes has duration
// T_j / 2 and peak |theta| A_j; the exact pendulum period 4 K(sin(A/2)) / w_n
// (K the complete elliptic integral of the first kind) gives w_n for each,
// averaged. The energy m g lc (1 - cos A) decays as exp(-beta t) for light
// damping: beta from a least-squares line through ln(1 - cos A_j). theta0 and
// omega0 from a quadratic least-squares fit of the first samples.
Guess FirstGuess(const SwingRecord& r, const std::vector<double>& passes) {
  Guess g{};
  double sum_w = 0.0;
  std::vector<double> tj, lj;
  for (std::size_t j = 0; j + 1 < passes.size(); ++j) {
    const auto i0 = static_cast<std::size_t>((passes[j] - r.t0_s) / r.period_s) + 1;
    const auto i1 = std::min(r.theta_rad.size() - 1,
                             static_cast<std::size_t>((passes[j + 1] - r.t0_s) / r.period_s));
    double a = 0.0;
    for (std::size_t i = i0; i <= i1; ++i) a = std::max(a, std::abs(r.theta_rad[i]));
    a = std::min(a, 0.999 * kPi);  // K diverges at pi (a swing over the top)
    const double half = passes[j + 1] - passes[j];
    sum_w += 2.0 * std::comp_ellint_1(std::sin(0.5 * a)) / half;
    tj.push_back(0.5 * (passes[j] + passes[j + 1]));
    lj.push_back(std::log(std::max(1.0 - std::cos(a), 1e-300)));
  }
  g.omega_n = sum_w / static_cast<double>(passes.size() - 1);
  if (tj.size() >= 2) {
    double mt = 0.0, ml = 0.0;
    for (std::size_t j = 0; j < tj.size(); ++j) mt += tj[j], ml += lj[j];
    mt /= static_cast<double>(tj.size());
    ml /= static_cast<double>(tj.size());
    double stt = 0.0, stl = 0.0;
    for (std::size_t j = 0; j < tj.size(); ++j) {
      stt += (tj[j] - mt) * (tj[j] - mt);
      stl += (tj[j] - mt) * (lj[j] - ml);
    }
    g.beta = stt > 0.0 ? -stl / stt : 0.0;
  }
  g.beta = std::max(g.beta, 1e-4 * g.omega_n);  // a start strictly inside beta >= 0
  // quadratic through the first samples (a tenth of a cycle, at least 5)
  const auto n_fit = std::clamp<std::size_t>(
      static_cast<std::size_t>(0.1 * 2.0 * kPi / g.omega_n / r.period_s), 5, r.theta_rad.size());
  Eigen::MatrixXd A(static_cast<Eigen::Index>(n_fit), 3);
  Eigen::VectorXd y(static_cast<Eigen::Index>(n_fit));
  for (std::size_t i = 0; i < n_fit; ++i) {
    const double t = static_cast<double>(i) * r.period_s;
    A.row(static_cast<Eigen::Index>(i)) << 1.0, t, t * t;
    y[static_cast<Eigen::Index>(i)] = r.theta_rad[i];
  }
  const Eigen::Vector3d c = A.colPivHouseholderQr().solve(y);
  g.theta0 = c[0];
  g.omega0 = c[1];
  return g;
}

// RK4 sub-steps per interval of length h so that w_n h_sub <= limit
int SubstepsFor(double omega_n, double h, double limit) {
  return std::clamp(static_cast<int>(std::ceil(omega_n * h / limit)), 1, 10000);
}

// Eq 24 on y = (s, c, w) = (sin th, cos th, thd): s' = c w, c' = -s w,
// w' = -k s - beta w; RK4, `substeps` steps per sample interval h. Calls
// visit(i, s, c) at every `stride`-th sample i.
template <typename Visit>
void Integrate(double k, double beta, double th0, double w0, double h, std::size_t samples,
               std::size_t stride, int substeps, Visit&& visit) {
  double s = std::sin(th0), c = std::cos(th0), w = w0;
  visit(std::size_t{0}, s, c);
  const double hs = h * static_cast<double>(stride) / substeps, half = 0.5 * hs, sixth = hs / 6.0;
  for (std::size_t i = stride; i < samples; i += stride) {
    for (int j = 0; j < substeps; ++j) {
      const double k1s = c * w, k1c = -s * w, k1w = -k * s - beta * w;
      const double s2 = s + half * k1s, c2 = c + half * k1c, w2 = w + half * k1w;
      const double k2s = c2 * w2, k2c = -s2 * w2, k2w = -k * s2 - beta * w2;
      const double s3 = s + half * k2s, c3 = c + half * k2c, w3 = w + half * k2w;
      const double k3s = c3 * w3, k3c = -s3 * w3, k3w = -k * s3 - beta * w3;
      const double s4 = s + hs * k3s, c4 = c + hs * k3c, w4 = w + hs * k3w;
      const double k4s = c4 * w4, k4c = -s4 * w4, k4w = -k * s4 - beta * w4;
      s += sixth * (k1s + 2.0 * k2s + 2.0 * k3s + k4s);
      c += sixth * (k1c + 2.0 * k2c + 2.0 * k3c + k4c);
      w += sixth * (k1w + 2.0 * k2w + 2.0 * k3w + k4w);
    }
    visit(i, s, c);
  }
}

// parameters searched: x = (w_n, beta, theta0, omega0, delta), delta the
// record's angle offset (measured = simulated + delta); reported and
// differentiated as (J, b, theta0, omega0, delta)
constexpr int kParams = 5;

// the model's reading at every sample: eq 24 from (th0, w0) plus the offset,
// with q = (J, b, th0, w0, offset) and mgl = m g lc
std::vector<double> Reading(double mgl, const std::array<double, kParams>& q, double h,
                            std::size_t n, int substeps) {
  std::vector<double> th = SimulateSwing(mgl / q[0], q[1] / q[0], q[2], q[3], h, n, substeps);
  for (double& v : th) v += q[4];
  return th;
}

// The measured angles as points on the unit circle, for the chord error.
struct Target {
  std::vector<double> cos_m, sin_m;
  double h;
};

struct Stage {
  const Target* target;
  std::size_t stride;
  int substeps;
  long evaluations = 0;
};

double ChordSse(const Stage& st, const double* x) {
  const Target& tg = *st.target;
  // the simulated point on the unit circle turned by delta
  const double cd = std::cos(x[4]), sd = std::sin(x[4]);
  double sse = 0.0;
  Integrate(x[0] * x[0], x[1], x[2], x[3], tg.h, tg.cos_m.size(), st.stride, st.substeps,
            [&](std::size_t i, double s, double c) {
              const double dc = c * cd - s * sd - tg.cos_m[i], ds = s * cd + c * sd - tg.sin_m[i];
              sse += dc * dc + ds * ds;
            });
  return std::isfinite(sse) ? sse : 1e300;
}

double NloptObjective(unsigned n, const double* x, double* grad, void* data) {
  (void)n;
  (void)grad;  // Nelder-Mead uses no gradient
  auto* st = static_cast<Stage*>(data);
  ++st->evaluations;
  return ChordSse(*st, x);
}

struct StageResult {
  std::vector<double> x;
  double f;
  bool converged;
};

StageResult RunSimplex(Stage& st, std::vector<double> x, const std::vector<double>& step,
                       double ftol_rel, const std::vector<double>& xtol_abs, long max_eval) {
  nlopt::opt opt(nlopt::LN_NELDERMEAD, kParams);
  opt.set_min_objective(NloptObjective, &st);
  opt.set_lower_bounds({1e-6 * x[0], 0.0, -HUGE_VAL, -HUGE_VAL, -HUGE_VAL});
  opt.set_initial_step(step);
  opt.set_ftol_rel(ftol_rel);
  opt.set_xtol_abs(xtol_abs);
  opt.set_maxeval(static_cast<int>(max_eval));
  double f = 0.0;
  nlopt::result res = nlopt::FAILURE;
  try {
    res = opt.optimize(x, f);
  } catch (const std::exception& e) {
    throw NumericalError(fmt::format("the simplex search failed: {}", e.what()));
  }
  return {x, f, res != nlopt::MAXEVAL_REACHED};
}

// CheckSwingRecord's checks; returns the passes through hanging, which the
// first guess reuses
std::vector<double> CheckedPasses(const SwingRecord& r) {
  const std::string& src = r.source;
  const std::size_t n = r.theta_rad.size();
  if (n < kMinSwingSamples || n > kMaxSwingSamples) {
    throw InputError(fmt::format("{}: {} samples; the fit takes {} to {}", src, n, kMinSwingSamples,
                                 kMaxSwingSamples));
  }
  if (!(r.period_s >= 1e-6) || !(r.period_s <= 10.0) || !(std::abs(r.t0_s) <= 1e9)) {
    throw InputError(fmt::format(
        "{}: sample period {} s from t0 = {} s: expected a period of 1 us to 10 s and |t0| <= "
        "1e9 s",
        src, r.period_s, r.t0_s));
  }
  for (std::size_t i = 0; i < n; ++i) {
    const double th = r.theta_rad[i];
    if (!(std::abs(th) <= kMaxSwingAngle)) {
      throw InputError(fmt::format(
          "{}: sample {}: theta = {} rad: expected a finite angle within 2 pi of hanging", src,
          i + 1, th));
    }
    if (i > 0 && std::abs(th - r.theta_rad[i - 1]) > kPi) {
      throw InputError(fmt::format(
          "{}: sample {}: theta jumps by {:.6g} rad: more than pi between samples is a wrapped "
          "angle or a pendulum going over the top, not a swing",
          src, i + 1, th - r.theta_rad[i - 1]));
    }
  }
  double peak = 0.0;
  for (double th : r.theta_rad) peak = std::max(peak, std::abs(th));
  if (peak == 0.0) {
    throw InputError(
        fmt::format("{}: theta is 0 throughout: the record never leaves hanging", src));
  }
  std::vector<double> passes = ZeroCrossings(r);
  if (passes.size() < 3) {
    throw InputError(fmt::format(
        "{}: the swing passes through hanging (theta = 0) {} time(s) in {:.3f} s; the fit needs "
        "at least one full swing (3 passes). Record longer, or check the angle's zero: theta "
        "must be 0 with the pendulum hanging (an angle offset shifts it)",
        src, passes.size(), static_cast<double>(n - 1) * r.period_s));
  }
  return passes;
}

}  // namespace

void CheckSwingRecord(const SwingRecord& r) { CheckedPasses(r); }

std::vector<double> SimulateSwing(double k, double beta, double theta0, double omega0,
                                  double period_s, std::size_t samples, int substeps) {
  std::vector<double> th(samples);
  Integrate(k, beta, theta0, omega0, period_s, samples, 1, substeps,
            [&](std::size_t i, double s, double c) { th[i] = std::atan2(s, c); });
  // unwrap, starting from the branch of theta0 (a swing may pass beyond pi)
  double offset = std::round((theta0 - (samples > 0 ? th[0] : 0.0)) / (2.0 * kPi)) * 2.0 * kPi;
  for (std::size_t i = 0; i < samples; ++i) {
    if (i > 0) {
      const double jump = th[i] + offset - th[i - 1];
      offset -= std::round(jump / (2.0 * kPi)) * 2.0 * kPi;
    }
    th[i] += offset;
  }
  return th;
}

PendulumFit FitPendulum(const SwingRecord& r, const PendulumFitOptions& o) {
  const auto positive = [](double v) { return v > 0.0 && std::isfinite(v); };
  if (!positive(o.mass_kg) || !positive(o.com_m) || !positive(o.gravity_m_per_s2)) {
    throw InputError(
        fmt::format("mass {} kg, centre of mass {} m, g {} m/s^2: eq 24 needs each finite and > 0",
                    o.mass_kg, o.com_m, o.gravity_m_per_s2));
  }
  if (o.extra_starts < 0 || o.extra_starts > 20) {
    throw InputError(fmt::format("extra starts {}: expected 0 to 20", o.extra_starts));
  }
  if (o.max_evaluations < 100) {
    throw InputError(fmt::format("evaluation limit {}: expected at least 100", o.max_evaluations));
  }
  const std::vector<double> passes = CheckedPasses(r);
  const std::size_t n = r.theta_rad.size();
  const double h = r.period_s, span = static_cast<double>(n - 1) * h;
  const Guess g = FirstGuess(r, passes);

  Target target{std::vector<double>(n), std::vector<double>(n), h};
  for (std::size_t i = 0; i < n; ++i) {
    target.cos_m[i] = std::cos(r.theta_rad[i]);
    target.sin_m[i] = std::sin(r.theta_rad[i]);
  }

  PendulumFit fit;
  fit.samples = n;
  fit.guess_frequency_rad_s = g.omega_n;
  fit.guess_decay_rate_per_s = g.beta;

  // Coarse stage: about 1000 samples, RK4 at w h <= 0.1 (phase error ~1e-5
  // rad over the record, ample to choose a basin), from the guess and from
  // frequencies half a cycle over the record apart on either side: the spacing
  // at which a phase slip of a whole cycle would be a separate minimum.
  const double cycle = 2.0 * kPi / span;  // w_n change that slips one cycle over the record
  Stage coarse{&target, std::max<std::size_t>(1, n / 1000), 1, 0};
  coarse.substeps = SubstepsFor(g.omega_n, h * static_cast<double>(coarse.stride), 0.1);
  const std::vector<double> coarse_step = {0.25 * cycle, 0.5 * std::max(g.beta, 1.0 / span), 0.02,
                                           0.1, 0.01};
  const std::vector<double> coarse_xtol = {1e-4 * cycle, 1e-4 / span, 1e-5, 1e-4, 1e-5};
  StageResult best{{}, HUGE_VAL, true};
  for (int j = -o.extra_starts; j <= o.extra_starts; ++j) {
    const std::vector<double> x0 = {g.omega_n + 0.5 * j * cycle, g.beta, g.theta0, g.omega0, 0.0};
    if (!(x0[0] > 0.0)) continue;
    const StageResult sr =
        RunSimplex(coarse, x0, coarse_step, 1e-7, coarse_xtol, o.max_evaluations);
    if (sr.f < best.f) best = sr;
    fit.converged = fit.converged && sr.converged;
  }

  if (best.x.empty()) {
    throw NumericalError(
        fmt::format("{}: the first guess gave no usable start (natural frequency {} rad/s)",
                    r.source, g.omega_n));
  }

  // Polish on the whole record, RK4 at w h <= 0.01 (global error ~1e-8 rad
  // over a 20 s record, far below any encoder's count).
  Stage full{&target, 1, SubstepsFor(best.x[0], h, 0.01), 0};
  const std::vector<double> fine_step = {0.01 * cycle, 0.05 * std::max(best.x[1], 1.0 / span),
                                         0.002, 0.01, 0.001};
  const std::vector<double> fine_xtol = {1e-9 * cycle, 1e-9 / span, 1e-9, 1e-8, 1e-9};
  const StageResult sr = RunSimplex(full, best.x, fine_step, 1e-12, fine_xtol, o.max_evaluations);
  fit.converged = fit.converged && sr.converged;
  fit.iterations = coarse.evaluations + full.evaluations;
  fit.substeps = full.substeps;

  const double mgl = o.mass_kg * o.gravity_m_per_s2 * o.com_m;
  const double wn = sr.x[0], beta = sr.x[1];
  fit.natural_frequency_rad_s = wn;
  fit.decay_rate_per_s = beta;
  fit.J = mgl / (wn * wn);
  fit.b = beta * fit.J;
  fit.theta0_rad = sr.x[2];
  fit.omega0_rad_s = sr.x[3];
  fit.offset_rad = sr.x[4];

  // residuals and the sensitivity of the modelled reading to (J, b, th0, w0, delta)
  const auto simulate = [&](const std::array<double, kParams>& q) {
    return Reading(mgl, q, h, n, full.substeps);
  };
  const std::array<double, kParams> p = {fit.J, fit.b, fit.theta0_rad, fit.omega0_rad_s,
                                         fit.offset_rad};
  const std::vector<double> model = simulate(p);
  double sse = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double e = std::remainder(r.theta_rad[i] - model[i], 2.0 * kPi);
    sse += e * e;
  }
  fit.rms_residual_rad = std::sqrt(sse / static_cast<double>(n));

  // central differences; steps ~1e-6 of each parameter's scale keep the
  // truncation (~1e-12) and the round-off (~1e-10 relative) both small
  const std::array<double, kParams> dp = {1e-6 * fit.J, 1e-6 * std::max(fit.b, 1e-3 * fit.J * wn),
                                          1e-6, 1e-6 * std::max(1.0, wn), 1e-6};
  Eigen::MatrixXd S(static_cast<Eigen::Index>(n), kParams);
  for (std::size_t j = 0; j < kParams; ++j) {
    std::array<double, kParams> hi = p, lo = p;
    hi[j] += dp[j];
    lo[j] -= dp[j];
    if (j == 1) lo[1] = std::max(lo[1], 0.0);  // b >= 0 in the model
    const std::vector<double> a = simulate(hi), c = simulate(lo);
    const double width = hi[j] - lo[j];
    for (std::size_t i = 0; i < n; ++i) {
      S(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = (a[i] - c[i]) / width;
    }
  }
  // cov = s^2 (S'S)^-1, from a QR of S with scaled columns (the columns differ
  // by orders of magnitude)
  using MatrixP = Eigen::Matrix<double, kParams, kParams>;
  const Eigen::Matrix<double, kParams, 1> scale = S.colwise().norm().transpose().cwiseMax(1e-300);
  const Eigen::MatrixXd Sn = S * scale.cwiseInverse().asDiagonal();
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(Sn);
  const MatrixP R = qr.matrixQR().topRows(kParams).triangularView<Eigen::Upper>();
  const MatrixP Rinv = R.triangularView<Eigen::Upper>().solve(MatrixP::Identity().eval());
  const MatrixP cov_n = Rinv * Rinv.transpose();
  const double s2 = sse / static_cast<double>(n - kParams);
  const std::array<std::array<double, 2>*, kParams> cis = {&fit.J_ci, &fit.b_ci, &fit.theta0_ci,
                                                           &fit.omega0_ci, &fit.offset_ci};
  for (std::size_t j = 0; j < kParams; ++j) {
    const auto jj = static_cast<Eigen::Index>(j);
    const double sd = std::sqrt(s2 * cov_n(jj, jj)) / scale[jj];
    *cis[j] = {p[j] - kZ95 * sd, p[j] + kZ95 * sd};
  }

  bool finite = std::isfinite(fit.rms_residual_rad);
  for (std::size_t j = 0; j < kParams; ++j) {
    finite =
        finite && std::isfinite(p[j]) && std::isfinite((*cis[j])[0]) && std::isfinite((*cis[j])[1]);
  }
  if (!finite) {
    throw NumericalError(fmt::format("{}: the fit did not give finite estimates", r.source));
  }
  return fit;
}

std::vector<double> FittedSwing(const PendulumFit& fit, const SwingRecord& r,
                                const PendulumFitOptions& o) {
  return Reading(o.mass_kg * o.gravity_m_per_s2 * o.com_m,
                 {fit.J, fit.b, fit.theta0_rad, fit.omega0_rad_s, fit.offset_rad}, r.period_s,
                 r.theta_rad.size(), std::max(1, fit.substeps));
}

SwingRecord SynthesizeSwing(const SwingSynthesis& s) {
  const auto positive = [](double v) { return v > 0.0 && std::isfinite(v); };
  if (!positive(s.J) || !(s.b >= 0.0) || !std::isfinite(s.b) || !positive(s.mass_kg) ||
      !positive(s.com_m) || !positive(s.gravity_m_per_s2)) {
    throw InputError(fmt::format(
        "synthetic swing: J {} kg m^2, mass {} kg, com {} m, g {} m/s^2 must be finite and > 0, "
        "b {} N m s/rad finite and >= 0",
        s.J, s.mass_kg, s.com_m, s.gravity_m_per_s2, s.b));
  }
  if (!std::isfinite(s.release_rad) || std::abs(s.release_rad) >= kPi) {
    throw InputError(fmt::format("release angle {} rad: expected |angle| < pi", s.release_rad));
  }
  if (!(s.record_delay_s >= 0.0) || !(s.record_delay_s <= 3600.0) || !positive(s.duration_s) ||
      s.duration_s > 3600.0 || !positive(s.rate_hz) || s.rate_hz > 1e6 ||
      s.duration_s * s.rate_hz + 1.0 > static_cast<double>(kMaxSwingSamples)) {
    throw InputError(fmt::format(
        "synthetic swing: delay {} s in [0, 3600], duration {} s in (0, 3600], rate {} Hz in "
        "(0, 1e6] and at most {} samples expected",
        s.record_delay_s, s.duration_s, s.rate_hz, kMaxSwingSamples));
  }
  if (s.counts_per_rev < 0 || s.counts_per_rev > (std::int64_t{1} << 40) ||
      !(s.noise_std_rad >= 0.0) || !(s.noise_std_rad <= kPi)) {
    throw InputError(fmt::format(
        "encoder counts per revolution {}: expected 0 (none) to 2^40; noise std {} rad: expected "
        "0 to pi",
        s.counts_per_rev, s.noise_std_rad));
  }
  const double k = s.mass_kg * s.gravity_m_per_s2 * s.com_m / s.J, beta = s.b / s.J;
  const auto f = [&](const Eigen::Vector2d& y) {
    return Eigen::Vector2d(y[1], -k * std::sin(y[0]) - beta * y[1]);
  };
  DopriOptions opt;
  opt.rtol = 1e-12;
  opt.atol = 1e-14;
  opt.initial_step = 1e-4;
  Eigen::Vector2d y(s.release_rad, 0.0);
  if (s.record_delay_s > 0.0) y = DopriIntegrate(f, y, s.record_delay_s, opt);

  SwingRecord rec;
  rec.t0_s = 0.0;
  rec.period_s = 1.0 / s.rate_hz;
  rec.source = "synthetic swing";
  const auto n = static_cast<std::size_t>(std::llround(s.duration_s * s.rate_hz)) + 1;
  rec.theta_rad.reserve(n);
  // the simulator's sensor model (plant/sensors.hpp): the encoder's whole
  // counts, then the noise added to the measured signal
  GaussianNoise noise(s.seed);
  SensorChannel sensor;
  if (s.counts_per_rev > 0)
    sensor.encoder = Encoder(2.0 * kPi / static_cast<double>(s.counts_per_rev));
  sensor.noise_variance = s.noise_std_rad * s.noise_std_rad;
  for (std::size_t i = 0; i < n; ++i) {
    if (i > 0) y = DopriIntegrate(f, y, rec.period_s, opt);
    rec.theta_rad.push_back(sensor.Read(y[0], noise));
  }
  return rec;
}

}  // namespace cpdip
