// The float code's bound against the C++ double controller (float_bound.hpp).

#include "cpdip/codegen/float_bound.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "cpdip/control/derivative_filter.hpp"

namespace cpdip::codegen {

namespace {

/// ||.||_1 of the responses of a filter's output y to a unit error put into
/// y, s1 or s2 at one step (the rounding errors each step commits), and to a
/// unit impulse at its input u: sum_j |h(j)| until the tail is below 1e-30
/// of the sum (the filter is stable: Tustin keeps its poles in the unit disc).
struct FilterGains {
  double y = 0, s1 = 0, s2 = 0, u = 0;
};
FilterGains Gains(const DerivativeFilter& f) {
  const auto response = [&](double y0, double s10, double s20, double u0) {
    double s1 = 0, s2 = 0, sum = 0;
    for (int j = 0; j < 1000000; ++j) {
      const double u = j == 0 ? u0 : 0.0;
      const double y = f.b0() * u + s1 + (j == 0 ? y0 : 0.0);
      s1 = -f.a1() * y + s2 + (j == 0 ? s10 : 0.0);
      s2 = f.b2() * u - f.a2() * y + (j == 0 ? s20 : 0.0);
      sum += std::abs(y);
      if (j > 100 && std::abs(s1) + std::abs(s2) < 1e-30 * sum) break;
    }
    return sum;
  };
  return {response(1, 0, 0, 0), response(0, 1, 0, 0), response(0, 0, 1, 0), response(0, 0, 0, 1)};
}

/// The float code against the C++ double controller, each period's command
/// within a bound derived from the double run alone (never from the float
/// results). The float code is the double code with every constant rounded
/// to float and every operation rounded to float, so by the standard model
/// fl(a op b) = (a op b)(1 + d), |d| <= uf = 2^-24, gn = n uf / (1 - n uf)
/// (Higham, Accuracy and Stability of Numerical Algorithms, ch. 2-3):
///   - a position, (counts + zero) * res with res rounded: |dy| <= g2 |y|
///     (the counts are exact integers below 2^24);
///   - a filter step commits errors of at most g3 (|b0 u| + |s1|) in y,
///     g3 (|a1 y| + |s2|) in s1 and g3 (|b2 u| + |a2 y|) in s2 (the
///     coefficient's rounding, the product's, the sum's). The filter is
///     linear and stable, so its output's error is at most the largest such
///     error times the l1 norm of the output's response to it, plus the
///     input's error times the l1 norm of its impulse response (Gains);
///   - a swing-up's plan rounded: the filters' input y - r and the rate
///     r + H(.) gain g1 (|r| + |y - r|) and g1 (|r| + |xd|);
///   - the law: |dv| <= sum |K_i| (|de_i| + g1 |r_i|) (1 + g1) + g9 (sum |K_i
///     (e_i - r_i)| + |u_plan| + |d|) (K, r, u_plan rounded, six products, five
///     sums in a tree, the plan's or the test signal's sum);
///   - the limits are 1-Lipschitz in each argument (+-10 V is exact in
///     float); with a slew limit an error may carry to the next period:
///     |du_k| <= max(|dv_k|, |du_{k-1}| + g2 (|u_{k-1}| + step) + g1 step).
/// The magnitudes are the double run's maxima; the float run's differ from
/// them by the bound itself (relative 1e-6 here), which the factor 2 on the
/// rates covers. The comparison stops at the first trip of either (a float
/// estimate at a limit may cross it a period before or after the double).
}  // namespace

std::vector<double> FloatBounds(const ControllerParams& p, std::span<const ControllerOutput> want) {
  const TrackingSchedule* plan = p.tracking.get();
  const double uf = std::ldexp(1.0, -24);
  const auto gamma = [uf](int n) { return n * uf / (1 - n * uf); };
  const std::array<DerivativeFilter, 3> filters = {
      DerivativeFilter(p.filters.cart_cutoff_hz, p.filters.damping, p.period_s),
      DerivativeFilter(p.filters.link_cutoff_hz, p.filters.damping, p.period_s),
      DerivativeFilter(p.filters.link_cutoff_hz, p.filters.damping, p.period_s)};
  std::array<FilterGains, 3> gains{};
  for (int i = 0; i < 3; ++i) gains[i] = Gains(filters[i]);
  std::vector<double> bounds;
  // the double run's filters again, for the magnitudes of their terms
  const auto plan_state = [&](std::size_t k) -> const State* {
    return plan ? &plan->x[std::min<std::size_t>(k, plan->x.size() - 1)] : nullptr;
  };
  const bool on_error = plan && plan->filter_tracking_error;
  std::array<double, 3> max_y{}, max_in{}, max_r{}, max_rate{}, max_rate_r{};
  std::array<double, 3> xi_y{}, xi_1{}, xi_2{};
  for (int i = 0; i < 3; ++i) {
    const DerivativeFilter& f = filters[i];
    double s1 = 0, s2 = 0;
    for (std::size_t k = 0; k < want.size(); ++k) {
      const State& e = want[k].estimate;
      const double r = on_error ? (*plan_state(k))[i] : 0.0;
      const double in = e[i] - r;
      if (k == 0) s1 = s2 = f.b2() * in;
      const double y = f.b0() * in + s1;
      xi_y[i] = std::max(xi_y[i], gamma(3) * (std::abs(f.b0() * in) + std::abs(s1)));
      s1 = -f.a1() * y + s2;
      xi_1[i] = std::max(xi_1[i], gamma(3) * (std::abs(f.a1() * y) + std::abs(s2)));
      s2 = f.b2() * in - f.a2() * y;
      xi_2[i] = std::max(xi_2[i], gamma(3) * (std::abs(f.b2() * in) + std::abs(f.a2() * y)));
      max_y[i] = std::max(max_y[i], std::abs(e[i]));
      max_in[i] = std::max(max_in[i], std::abs(in));
      max_r[i] = std::max(max_r[i], std::abs(r));
      max_rate[i] = std::max(max_rate[i], std::abs(e[3 + i]));
      max_rate_r[i] = std::max(max_rate_r[i], on_error ? std::abs((*plan_state(k))[3 + i]) : 0.0);
    }
  }
  std::array<double, 6> de{};
  for (int i = 0; i < 3; ++i) {
    de[i] = gamma(2) * max_y[i];
    const double input_error = de[i] + (on_error ? gamma(1) * (max_r[i] + max_in[i]) : 0.0);
    de[3 + i] = 2.0 * (gains[i].y * xi_y[i] + gains[i].s1 * xi_1[i] + gains[i].s2 * xi_2[i] +
                       gains[i].u * input_error) +
                (on_error ? gamma(1) * (max_rate_r[i] + max_rate[i]) : 0.0);
  }
  const bool slew = p.max_slew_v_per_s < std::numeric_limits<double>::infinity();
  const double step = p.max_slew_v_per_s * p.period_s;
  double du_prev = 0.0;
  for (std::size_t k = 0; k < want.size(); ++k) {
    const State& e = want[k].estimate;
    const bool tracking = want[k].planned != nullptr;
    const Gain& K = tracking ? plan->K[k] : p.K;
    const State& r = tracking ? *want[k].planned : p.x_ref;
    double dv = 0.0,
           mag = tracking ? std::abs(plan->u[k]) : std::abs(p.test_signal.impulse_amplitude_v);
    for (int i = 0; i < 6; ++i) {
      dv += std::abs(K[i]) * (de[i] + gamma(1) * std::abs(r[i])) * (1 + gamma(1));
      mag += std::abs(K[i] * (e[i] - r[i]));
    }
    dv += gamma(9) * mag;
    double du = dv;
    if (slew) {
      const double last = k ? std::abs(want[k - 1].u_v) : 0.0;
      du = std::max(dv, du_prev + gamma(2) * (last + step) + gamma(1) * step);
    }
    du_prev = du;
    bounds.push_back(du);
  }
  return bounds;
}

}  // namespace cpdip::codegen
