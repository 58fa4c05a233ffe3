#pragma once
// The model of a logged run's counts (internal to ident/log_fit.cpp): the
// rig's Euler-Lagrange dynamics with every constant a scalar of any type
// (Ceres' Jets for the fit's derivatives), its drive with the lag, and the
// rail's Coulomb friction smoothed. The same equations as
// EulerLagrangeModel::Derivative (its header gives them; a test holds the
// two equal), with the coefficients computed from the rig's keys here so
// that a derivative reaches the keys themselves.

#include <Eigen/Core>

#include <array>
#include <cmath>

#include "cpdip/model/euler_lagrange_terms.hpp"

namespace cpdip::ident {

/// The constants the model has, each a rig key.
enum Constant : int {
  kCartMass,
  kLink1Mass,
  kLink2Mass,
  kLink1Com,
  kLink2Com,
  kLink1Length,
  kLink1Inertia,
  kLink2Inertia,
  kGravity,
  kCartFriction,
  kLink1Friction,
  kLink2Friction,
  kCoulomb,
  kNewtonPerVolt,
  kSpeedPerVolt,
  kSpeedLoopGain,
  kLag,
  kConstants
};

/// the Coulomb friction's smoothing: Fc tanh(xd / this), m/s
constexpr double kCoulombSmoothing = 0.001;
/// at or below this a lag is none (the drive acts on the command itself),
/// s; above it the lag's formulas are smooth down to it (the fit keeps a
/// fitted lag at 1 us or more, where e^(-h / lag) is 0 and its mean lag / h)
constexpr double kNoLag = 0.0;

struct Form {
  bool speed = false;           ///< the drive in speed mode
  bool paper_friction = false;  ///< FrictionModel::kPaper (eq 5 literally)
};

/// xdot for the state x under the drive's voltage v (after its lag).
template <class T>
Eigen::Matrix<T, 6, 1> Derivative(const std::array<T, kConstants>& p, const Form& form,
                                  const Eigen::Matrix<T, 6, 1>& x, const T& v) {
  using std::tanh;
  const T &m0 = p[kCartMass], &m1 = p[kLink1Mass], &m2 = p[kLink2Mass];
  const T &l1 = p[kLink1Com], &l2 = p[kLink2Com], &lp1 = p[kLink1Length];
  const T m_total = m0 + m1 + m2;
  const T a = m1 * l1 + m2 * lp1;
  const T b = m2 * l2;
  const T c = m2 * lp1 * l2;
  const T j12 = m1 * l1 * l1 + p[kLink1Inertia] + m2 * (lp1 * lp1 + l2 * l2) + p[kLink2Inertia];
  const T j2 = m2 * l2 * l2 + p[kLink2Inertia];
  const T k1 = p[kGravity] * a, k2 = p[kGravity] * b;
  const T d00 = p[kCartFriction];
  T d11 = p[kLink1Friction], d12 = T(0.0), d22 = p[kLink2Friction];
  if (form.paper_friction) {
    d11 = p[kLink1Friction] + p[kLink2Friction];
    d12 = -p[kLink2Friction];
  }

  const T drive =
      form.speed ? p[kSpeedLoopGain] * (p[kSpeedPerVolt] * v - x[3]) : p[kNewtonPerVolt] * v;
  const ElTerms<T> terms{m_total, a, b, c, j12, j2, k1, k2, d00, d11, d12, d22};
  return ElDerivative(terms, x, T(drive - p[kCoulomb] * tanh(x[3] / kCoulombSmoothing)));
}

/// One period of ts from x with the command u held, through the drive's
/// lag from v (both advanced): `substeps` RK4 steps, the drive acting on
/// the lag's exact mean over each (as the simulator's SimulatedPlant does).
template <class T>
void Period(const std::array<T, kConstants>& p, const Form& form, Eigen::Matrix<T, 6, 1>& x, T& v,
            double u, double ts, int substeps) {
  using std::exp;
  const double h = ts / substeps;
  const T& lag = p[kLag];
  const bool lagged = lag > kNoLag;
  T decay(0.0), mean(0.0);
  if (lagged) {
    decay = exp(-h / lag);
    mean = lag / h * (1.0 - decay);
  }
  for (int i = 0; i < substeps; ++i) {
    T vm(u);
    if (lagged) {
      vm = u + (v - u) * mean;
      v = u + (v - u) * decay;
    } else {
      v = T(u);
    }
    const Eigen::Matrix<T, 6, 1> k1 = Derivative(p, form, x, vm);
    const Eigen::Matrix<T, 6, 1> k2 =
        Derivative(p, form, Eigen::Matrix<T, 6, 1>(x + (0.5 * h) * k1), vm);
    const Eigen::Matrix<T, 6, 1> k3 =
        Derivative(p, form, Eigen::Matrix<T, 6, 1>(x + (0.5 * h) * k2), vm);
    const Eigen::Matrix<T, 6, 1> k4 = Derivative(p, form, Eigen::Matrix<T, 6, 1>(x + h * k3), vm);
    x += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
}

/// The lag's voltage after one period of ts with u held (closed form).
template <class T>
T LagPeriod(const T& lag, const T& v, double u, double ts) {
  using std::exp;
  if (!(lag > kNoLag)) return T(u);
  return u + (v - u) * exp(-ts / lag);
}

}  // namespace cpdip::ident
