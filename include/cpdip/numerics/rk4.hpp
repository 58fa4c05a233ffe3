#pragma once
/// @file
/// The classical fourth-order Runge-Kutta step, for any f(x) -> dx/dt.
///
/// \f[ k_1 = f(x),\ k_2 = f(x + \tfrac h2 k_1),\ k_3 = f(x + \tfrac h2 k_2),
///     \ k_4 = f(x + h k_3),\quad x^+ = x + \tfrac h6 (k_1 + 2k_2 + 2k_3 + k_4). \f]
/// Local error O(h^5), global error O(h^4).

namespace cpdip {

/// One RK4 step of length `h` from `x` for the autonomous right-hand side
/// `f` (a callable taking and returning the state type).
template <typename StateT, typename F>
StateT Rk4Step(const F& f, const StateT& x, double h) {
  const StateT k1 = f(x);
  const StateT k2 = f(StateT(x + (0.5 * h) * k1));
  const StateT k3 = f(StateT(x + (0.5 * h) * k2));
  const StateT k4 = f(StateT(x + h * k3));
  return x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
}

}  // namespace cpdip
