#pragma once
/// @file
/// Adaptive Dormand-Prince 5(4) integration (Dormand & Prince 1980, the
/// tableau of MATLAB's ode45 and SciPy's RK45), for accuracy checks of the
/// fixed-step RK4 loop: the 5th-order solution is propagated, the embedded
/// 4th-order one estimates the local error, and the step follows
/// h <- h * clamp(0.9 * err^(-1/5), 0.2, 5) with
/// err = max_i |e_i| / (atol + rtol * max(|x_i|, |x_i^+|)).

#include <fmt/format.h>

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

#include "cpdip/core/error.hpp"

namespace cpdip {

struct DopriOptions {
  double rtol = 1e-10;
  double atol = 1e-12;
  double initial_step = 1e-4;
  long max_steps = 10'000'000;
};

struct DopriStats {
  long accepted = 0;
  long rejected = 0;
};

/// Integrates dx/dt = f(x) from 0 to `duration`; returns x(duration).
/// Throws NumericalError if the step size underflows or max_steps is reached.
template <typename StateT, typename F>
StateT DopriIntegrate(const F& f, StateT x, double duration, const DopriOptions& o = {},
                      DopriStats* stats = nullptr) {
  constexpr double c2 = 1.0 / 5, c3 = 3.0 / 10, c4 = 4.0 / 5, c5 = 8.0 / 9;
  constexpr double a21 = 1.0 / 5;
  constexpr double a31 = 3.0 / 40, a32 = 9.0 / 40;
  constexpr double a41 = 44.0 / 45, a42 = -56.0 / 15, a43 = 32.0 / 9;
  constexpr double a51 = 19372.0 / 6561, a52 = -25360.0 / 2187, a53 = 64448.0 / 6561,
                   a54 = -212.0 / 729;
  constexpr double a61 = 9017.0 / 3168, a62 = -355.0 / 33, a63 = 46732.0 / 5247, a64 = 49.0 / 176,
                   a65 = -5103.0 / 18656;
  constexpr double b1 = 35.0 / 384, b3 = 500.0 / 1113, b4 = 125.0 / 192, b5 = -2187.0 / 6784,
                   b6 = 11.0 / 84;
  // 5th minus embedded 4th order weights
  constexpr double e1 = 71.0 / 57600, e3 = -71.0 / 16695, e4 = 71.0 / 1920, e5 = -17253.0 / 339200,
                   e6 = 22.0 / 525, e7 = -1.0 / 40;
  (void)c2;
  (void)c3;
  (void)c4;
  (void)c5;
  double t = 0.0, h = std::min(o.initial_step, duration);
  StateT k1 = f(x);
  long steps = 0;
  while (t < duration) {
    if (++steps > o.max_steps) {
      throw NumericalError(
          fmt::format("Dormand-Prince: {} steps without reaching t = {} s", o.max_steps, duration));
    }
    h = std::min(h, duration - t);
    if (h < 1e-15 * std::max(1.0, duration)) {
      throw NumericalError(fmt::format("Dormand-Prince: the step size underflowed at t = {} s", t));
    }
    const StateT k2 = f(StateT(x + h * a21 * k1));
    const StateT k3 = f(StateT(x + h * (a31 * k1 + a32 * k2)));
    const StateT k4 = f(StateT(x + h * (a41 * k1 + a42 * k2 + a43 * k3)));
    const StateT k5 = f(StateT(x + h * (a51 * k1 + a52 * k2 + a53 * k3 + a54 * k4)));
    const StateT k6 = f(StateT(x + h * (a61 * k1 + a62 * k2 + a63 * k3 + a64 * k4 + a65 * k5)));
    const StateT xn = x + h * (b1 * k1 + b3 * k3 + b4 * k4 + b5 * k5 + b6 * k6);
    const StateT k7 = f(xn);
    const StateT err = h * (e1 * k1 + e3 * k3 + e4 * k4 + e5 * k5 + e6 * k6 + e7 * k7);
    double norm = 0.0;
    for (Eigen::Index i = 0; i < x.size(); ++i) {
      const double scale = o.atol + o.rtol * std::max(std::abs(x[i]), std::abs(xn[i]));
      norm = std::max(norm, std::abs(err[i]) / scale);
    }
    if (!std::isfinite(norm)) {
      throw NumericalError(fmt::format("Dormand-Prince: the state is not finite at t = {} s", t));
    }
    if (norm <= 1.0) {
      t += h;
      x = xn;
      k1 = k7;  // first same as last
      if (stats) ++stats->accepted;
    } else if (stats) {
      ++stats->rejected;
    }
    h *= std::clamp(0.9 * std::pow(std::max(norm, 1e-10), -0.2), 0.2, 5.0);
  }
  return x;
}

}  // namespace cpdip
