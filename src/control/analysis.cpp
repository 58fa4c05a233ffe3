#include "cpdip/control/analysis.hpp"

#include <fmt/format.h>

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "cpdip/core/error.hpp"
#include "cpdip/core/units.hpp"
#include "cpdip/numerics/riccati.hpp"
#include "cpdip/numerics/spectral.hpp"

namespace cpdip {
namespace {

using Eigen::MatrixXd;
using Complex = std::complex<double>;

// L at s = j w (continuous) or z = e^{j w Ts} (discrete)
Complex Loop(const MatrixXd& A, const MatrixXd& B, const MatrixXd& K, double w, double ts) {
  const Complex s = ts > 0.0 ? std::exp(Complex(0.0, w * ts)) : Complex(0.0, w);
  Eigen::MatrixXcd m = -A.cast<Complex>();
  m.diagonal().array() += s;
  const Eigen::VectorXcd x = m.partialPivLu().solve(B.cast<Complex>());
  return (K.cast<Complex>() * x)(0, 0);
}

// bisection on a sign change of f between a and b (log-spaced frequencies)
template <typename F>
double Refine(const F& f, double a, double b) {
  double fa = f(a);
  for (int it = 0; it < 60; ++it) {
    const double m = std::sqrt(a * b);
    const double fm = f(m);
    if ((fm < 0) == (fa < 0)) {
      a = m;
      fa = fm;
    } else {
      b = m;
    }
  }
  return std::sqrt(a * b);
}

}  // namespace

ControllabilityReport Controllability(const MatrixXd& A, const MatrixXd& B) {
  const auto n = A.rows();
  MatrixXd c(n, n * B.cols());
  MatrixXd block = B;
  for (Eigen::Index k = 0; k < n; ++k) {
    c.middleCols(k * B.cols(), B.cols()) = block;
    block = A * block;
  }
  ControllabilityReport r;
  r.singular_values = SingularValues(c);
  const double tol =
      std::max(c.rows(), c.cols()) * std::numeric_limits<double>::epsilon() * r.singular_values[0];
  r.rank = static_cast<int>((r.singular_values.array() > tol).count());
  const double smin = r.singular_values[n - 1];
  r.condition = smin > 0 ? r.singular_values[0] / smin : std::numeric_limits<double>::infinity();
  r.pbh_min = std::numeric_limits<double>::infinity();
  for (const Complex& lambda : Eigenvalues(A)) {
    r.pbh_min = std::min(r.pbh_min, PbhSmallestSingularValue(A, B, lambda));
  }
  return r;
}

std::vector<Pole> ClosedLoopPoles(const MatrixXd& A, const MatrixXd& B, const MatrixXd& K,
                                  double period_s) {
  if (K.rows() != B.cols() || K.cols() != A.rows()) {
    throw InputError(
        fmt::format("gain K is {}x{}; expected {}x{}", K.rows(), K.cols(), B.cols(), A.rows()));
  }
  const Eigen::VectorXcd eig = Eigenvalues(A - B * K);
  std::vector<Pole> poles;
  for (Eigen::Index k = 0; k < A.rows(); ++k) {
    Pole p;
    p.value = eig[k];
    const Complex s = period_s > 0 ? std::log(p.value) / period_s : p.value;
    p.natural_frequency = std::abs(s);
    p.damping = p.natural_frequency > 0 ? -s.real() / p.natural_frequency : 1.0;
    poles.push_back(p);
  }
  std::sort(poles.begin(), poles.end(), [](const Pole& a, const Pole& b) {
    if (a.value.real() != b.value.real()) return a.value.real() > b.value.real();
    return a.value.imag() > b.value.imag();
  });
  return poles;
}

Margins LoopMargins(const MatrixXd& A, const MatrixXd& B, const MatrixXd& K, double period_s) {
  if (B.cols() != 1) {
    throw InputError(
        fmt::format("margins: the loop must have one input, B has {} columns", B.cols()));
  }
  Margins m;
  const std::vector<Pole> poles = ClosedLoopPoles(A, B, K, period_s);
  m.closed_loop_stable = std::all_of(poles.begin(), poles.end(), [&](const Pole& p) {
    return period_s > 0 ? std::abs(p.value) < 1.0 : p.value.real() < 0.0;
  });
  // a log grid over the band where anything can happen: four decades below the
  // slowest and above the fastest pole (discrete: up to Nyquist)
  const Eigen::VectorXcd ev = Eigenvalues(A);
  double lo = std::numeric_limits<double>::infinity(), hi = 0.0;
  for (const Pole& p : poles) {
    if (p.natural_frequency > 0) {
      lo = std::min(lo, p.natural_frequency);
      hi = std::max(hi, p.natural_frequency);
    }
  }
  for (Eigen::Index k = 0; k < ev.size(); ++k) {
    const double w = period_s > 0 ? std::abs(std::log(ev[k]) / period_s) : std::abs(ev[k]);
    if (w > 0 && std::isfinite(w)) {
      lo = std::min(lo, w);
      hi = std::max(hi, w);
    }
  }
  if (!std::isfinite(lo)) lo = hi = 1.0;
  lo *= 1e-4;
  hi *= 1e4;
  if (period_s > 0) hi = std::min(hi, std::numbers::pi / period_s * (1.0 - 1e-9));
  constexpr int kGrid = 4000;
  std::vector<double> w(kGrid);
  std::vector<Complex> l(kGrid);
  for (int i = 0; i < kGrid; ++i) {
    w[i] = lo * std::pow(hi / lo, static_cast<double>(i) / (kGrid - 1));
    l[i] = Loop(A, B, K, w[i], period_s);
  }
  m.min_return_difference = std::numeric_limits<double>::infinity();
  for (const Complex& x : l)
    m.min_return_difference = std::min(m.min_return_difference, std::abs(1.0 + x));

  const auto loop = [&](double f) { return Loop(A, B, K, f, period_s); };
  // L is real at w = 0 (where finite: A without an eigenvalue at s = 0, z = 1)
  // and, in discrete time, at Nyquist (z = -1): crossings the grid cannot see
  const auto real_point = [&](double f) {
    const Complex lp = loop(f);
    if (!std::isfinite(lp.real()) || std::abs(lp) > 1e12 || lp.real() >= 0) return;
    m.phase_crossovers_rad_s.push_back(f);
    const double k = 1.0 / std::abs(lp);
    if (k > 1.0 && (!m.gain_upper || k < *m.gain_upper)) m.gain_upper = k;
    if (k < 1.0 && (!m.gain_lower || k > *m.gain_lower)) m.gain_lower = k;
  };
  if (Eigen::FullPivLU<MatrixXd>(period_s > 0 ? MatrixXd(A - MatrixXd::Identity(A.rows(), A.rows()))
                                              : A)
          .rcond() > 1e-12) {
    real_point(0.0);
  }
  if (period_s > 0) real_point(std::numbers::pi / period_s);
  for (int i = 0; i + 1 < kGrid; ++i) {
    // phase crossovers: Im L changes sign where Re L < 0
    if ((l[i].imag() < 0) != (l[i + 1].imag() < 0)) {
      const double wp = Refine([&](double f) { return loop(f).imag(); }, w[i], w[i + 1]);
      const Complex lp = loop(wp);
      if (lp.real() < 0) {
        m.phase_crossovers_rad_s.push_back(wp);
        const double k = 1.0 / std::abs(lp);
        if (k > 1.0 && (!m.gain_upper || k < *m.gain_upper)) m.gain_upper = k;
        if (k < 1.0 && (!m.gain_lower || k > *m.gain_lower)) m.gain_lower = k;
      }
    }
    // gain crossovers: |L| - 1 changes sign
    const double g0 = std::abs(l[i]) - 1.0, g1 = std::abs(l[i + 1]) - 1.0;
    if ((g0 < 0) != (g1 < 0)) {
      const double wc = Refine([&](double f) { return std::abs(loop(f)) - 1.0; }, w[i], w[i + 1]);
      double pm = 180.0 + std::arg(loop(wc)) * kDegPerRad;
      if (pm > 180.0) pm -= 360.0;
      if (!m.phase_deg || std::abs(pm) < std::abs(*m.phase_deg)) {
        m.phase_deg = pm;
        m.gain_crossover_rad_s = wc;
      }
    }
  }
  return m;
}

std::optional<MatrixXd> CostMatrixOfGain(const MatrixXd& A, const MatrixXd& B, const MatrixXd& K,
                                         const MatrixXd& Q, const MatrixXd& R, double period_s) {
  const std::vector<Pole> poles = ClosedLoopPoles(A, B, K, period_s);
  for (const Pole& p : poles) {
    if (period_s > 0 ? std::abs(p.value) >= 1.0 : p.value.real() >= 0.0) return std::nullopt;
  }
  const MatrixXd ac = A - B * K;
  const MatrixXd c = Q + K.transpose() * R * K;
  if (period_s <= 0) return SolveLyapunov(ac, c);
  return SolveStein(ac, c);
}

}  // namespace cpdip
