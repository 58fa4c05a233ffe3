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

/// The constants of one evaluation, computed once from the keys (a window
/// of the fit evaluates its hundreds of periods with the same): the
/// Euler-Lagrange terms, the drive's and the lag's factors over a step.
template <class T>
struct Model {
  ElTerms<T> terms;
  T newton_per_volt, speed_per_volt, speed_loop_gain, coulomb;
  bool speed = false;
  bool lagged = false;
  T decay, mean;  ///< the lag's over a step of h: e^(-h / lag), (lag / h)(1 - e^(-h / lag))
  double h = 0.0;
  int substeps = 1;
};

/// The model of p at the period ts in `substeps` steps.
template <class T>
Model<T> MakeModel(const std::array<T, kConstants>& p, const Form& form, double ts = 1e-3,
                   int substeps = 1) {
  using std::exp;
  const T &m0 = p[kCartMass], &m1 = p[kLink1Mass], &m2 = p[kLink2Mass];
  const T &l1 = p[kLink1Com], &l2 = p[kLink2Com], &lp1 = p[kLink1Length];
  const T a = m1 * l1 + m2 * lp1;
  const T b = m2 * l2;
  T d11 = p[kLink1Friction], d12 = T(0.0), d22 = p[kLink2Friction];
  if (form.paper_friction) {
    d11 = p[kLink1Friction] + p[kLink2Friction];
    d12 = -p[kLink2Friction];
  }
  Model<T> m{
      ElTerms<T>{m0 + m1 + m2, a, b, m2 * lp1 * l2,
                 m1 * l1 * l1 + p[kLink1Inertia] + m2 * (lp1 * lp1 + l2 * l2) + p[kLink2Inertia],
                 m2 * l2 * l2 + p[kLink2Inertia], p[kGravity] * a, p[kGravity] * b,
                 p[kCartFriction], d11, d12, d22},
      p[kNewtonPerVolt],
      p[kSpeedPerVolt],
      p[kSpeedLoopGain],
      p[kCoulomb],
      form.speed,
      p[kLag] > kNoLag,
      T(0.0),
      T(0.0),
      ts / substeps,
      substeps};
  if (m.lagged) {
    m.decay = exp(-m.h / p[kLag]);
    m.mean = p[kLag] / m.h * (1.0 - m.decay);
  }
  return m;
}

/// xdot for the state x under the drive's voltage v (after its lag).
template <class T>
Eigen::Matrix<T, 6, 1> Derivative(const Model<T>& m, const Eigen::Matrix<T, 6, 1>& x, const T& v) {
  using std::tanh;
  const T drive =
      m.speed ? m.speed_loop_gain * (m.speed_per_volt * v - x[3]) : m.newton_per_volt * v;
  return ElDerivative(m.terms, x, T(drive - m.coulomb * tanh(x[3] / kCoulombSmoothing)));
}

/// The same from the keys themselves.
template <class T>
Eigen::Matrix<T, 6, 1> Derivative(const std::array<T, kConstants>& p, const Form& form,
                                  const Eigen::Matrix<T, 6, 1>& x, const T& v) {
  return Derivative(MakeModel(p, form), x, v);
}

/// One period from x with the command u held, through the drive's lag from
/// v (both advanced): `m.substeps` RK4 steps, the drive acting on the
/// lag's exact mean over each (as the simulator's SimulatedPlant does).
template <class T>
void Period(const Model<T>& m, Eigen::Matrix<T, 6, 1>& x, T& v, double u) {
  const double h = m.h;
  for (int i = 0; i < m.substeps; ++i) {
    T vm(u);
    if (m.lagged) {
      vm = u + (v - u) * m.mean;
      v = u + (v - u) * m.decay;
    } else {
      v = T(u);
    }
    const Eigen::Matrix<T, 6, 1> k1 = Derivative(m, x, vm);
    const Eigen::Matrix<T, 6, 1> k2 = Derivative(m, Eigen::Matrix<T, 6, 1>(x + (0.5 * h) * k1), vm);
    const Eigen::Matrix<T, 6, 1> k3 = Derivative(m, Eigen::Matrix<T, 6, 1>(x + (0.5 * h) * k2), vm);
    const Eigen::Matrix<T, 6, 1> k4 = Derivative(m, Eigen::Matrix<T, 6, 1>(x + h * k3), vm);
    x += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
}

}  // namespace cpdip::ident
