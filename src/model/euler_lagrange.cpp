#include "cpdip/model/euler_lagrange.hpp"

#include <fmt/format.h>

#include <Eigen/LU>
#include <cmath>
#include <numbers>

#include "cpdip/core/error.hpp"

namespace cpdip {
namespace {

struct AngleTrig {
  double s1, c1, s2, c2, s12, c12;
};

// one sincos per angle; th1 + th2 by the angle-sum identities
inline AngleTrig MakeTrig(double th1, double th2) {
  AngleTrig t;
  t.s1 = std::sin(th1);
  t.c1 = std::cos(th1);
  t.s2 = std::sin(th2);
  t.c2 = std::cos(th2);
  t.s12 = t.s1 * t.c2 + t.c1 * t.s2;
  t.c12 = t.c1 * t.c2 - t.s1 * t.s2;
  return t;
}

}  // namespace

std::string_view ToString(Equilibrium eq) {
  switch (eq) {
    case Equilibrium::kUpright:
      return "upright";
    case Equilibrium::kDown:
      return "down";
    case Equilibrium::kBottomUpTopDown:
      return "up-down";
    case Equilibrium::kBottomDownTopUp:
      return "down-up";
  }
  return "?";
}

Equilibrium ParseEquilibrium(std::string_view name) {
  if (name == "upright" || name == "up-up") return Equilibrium::kUpright;
  if (name == "down" || name == "down-down") return Equilibrium::kDown;
  if (name == "up-down") return Equilibrium::kBottomUpTopDown;
  if (name == "down-up") return Equilibrium::kBottomDownTopUp;
  throw InputError(
      fmt::format("equilibrium \"{}\": expected one of \"upright\" (up-up), \"down\" (down-down), "
                  "\"up-down\" (bottom link up, top down), \"down-up\" (bottom down, top up)",
                  name));
}

State EquilibriumState(Equilibrium eq) {
  constexpr double pi = std::numbers::pi;
  State x = State::Zero();
  switch (eq) {
    case Equilibrium::kUpright:
      break;
    case Equilibrium::kDown:
      x[1] = pi;
      break;
    case Equilibrium::kBottomUpTopDown:
      x[2] = pi;
      break;
    case Equilibrium::kBottomDownTopUp:
      x[1] = pi;
      x[2] = pi;
      break;
  }
  return x;
}

EulerLagrangeModel::EulerLagrangeModel(const Rig& rig) : rig_(rig) {
  Validate(rig_, "rig \"" + rig_.name + "\"");
  const double m0 = rig.cart.mass_kg, m1 = rig.link1.mass_kg, m2 = rig.link2.mass_kg;
  const double l1 = rig.link1.com_m, l2 = rig.link2.com_m, lp1 = rig.link1.length_m;
  const double i1 = rig.link1.inertia_kg_m2, i2 = rig.link2.inertia_kg_m2;
  const double g = rig.gravity_m_per_s2;
  m_total_ = m0 + m1 + m2;
  a_ = m1 * l1 + m2 * lp1;
  b_ = m2 * l2;
  c_ = m2 * lp1 * l2;
  two_c_ = 2.0 * c_;
  j12_ = m1 * l1 * l1 + i1 + m2 * (lp1 * lp1 + l2 * l2) + i2;
  j2_ = m2 * l2 * l2 + i2;
  m_total_j2_ = m_total_ * j2_;
  k1_ = g * a_;
  k2_ = g * b_;
  const double c = rig.cart.friction_n_s_per_m;
  const double b1 = rig.link1.friction_n_m_s_per_rad, b2 = rig.link2.friction_n_m_s_per_rad;
  damping_.setZero();
  damping_(0, 0) = c;
  if (rig.friction_model == FrictionModel::kPhysical) {
    damping_(1, 1) = b1;
    damping_(2, 2) = b2;
  } else {
    // eq 5: F_p1 = -b1 th1d - b2 (th1d - th2d), F_p2 = -b2 (th2d - th1d)
    damping_(1, 1) = b1 + b2;
    damping_(1, 2) = -b2;
    damping_(2, 1) = -b2;
    damping_(2, 2) = b2;
  }
  d00_ = damping_(0, 0);
  d11_ = damping_(1, 1);
  d12_ = damping_(1, 2);
  d22_ = damping_(2, 2);
}

Matrix3 EulerLagrangeModel::MassMatrix(const Vector3& q) const {
  const AngleTrig t = MakeTrig(q[1], q[2]);
  Matrix3 m;
  m(0, 0) = m_total_;
  m(0, 1) = m(1, 0) = -(a_ * t.c1 + b_ * t.c12);
  m(0, 2) = m(2, 0) = -b_ * t.c12;
  m(1, 1) = j12_ + 2.0 * c_ * t.c2;
  m(1, 2) = m(2, 1) = j2_ + c_ * t.c2;
  m(2, 2) = j2_;
  return m;
}

std::array<Matrix3, 3> EulerLagrangeModel::MassMatrixDerivatives(const Vector3& q) const {
  const AngleTrig t = MakeTrig(q[1], q[2]);
  std::array<Matrix3, 3> d;
  for (Matrix3& m : d) m.setZero();
  // d/dth1: only the cart-link couplings depend on th1
  d[1](0, 1) = d[1](1, 0) = a_ * t.s1 + b_ * t.s12;
  d[1](0, 2) = d[1](2, 0) = b_ * t.s12;
  // d/dth2
  d[2](0, 1) = d[2](1, 0) = b_ * t.s12;
  d[2](0, 2) = d[2](2, 0) = b_ * t.s12;
  d[2](1, 1) = -2.0 * c_ * t.s2;
  d[2](1, 2) = d[2](2, 1) = -c_ * t.s2;
  return d;
}

Vector3 EulerLagrangeModel::BiasForces(const Vector3& q, const Vector3& qd) const {
  const AngleTrig t = MakeTrig(q[1], q[2]);
  const double w1 = qd[1], w2 = qd[2], w12 = w1 + w2;
  return {a_ * t.s1 * w1 * w1 + b_ * t.s12 * w12 * w12, -c_ * t.s2 * (2.0 * w1 * w2 + w2 * w2),
          c_ * t.s2 * w1 * w1};
}

Matrix3 EulerLagrangeModel::CoriolisMatrix(const Vector3& q, const Vector3& qd) const {
  const std::array<Matrix3, 3> dm = MassMatrixDerivatives(q);
  Matrix3 c = Matrix3::Zero();
  for (int k = 0; k < 3; ++k) {
    for (int j = 0; j < 3; ++j) {
      for (int i = 0; i < 3; ++i) {
        c(k, j) += 0.5 * (dm[i](k, j) + dm[j](k, i) - dm[k](i, j)) * qd[i];
      }
    }
  }
  return c;
}

Vector3 EulerLagrangeModel::GravityForces(const Vector3& q) const {
  const AngleTrig t = MakeTrig(q[1], q[2]);
  return {0.0, -k1_ * t.s1 - k2_ * t.s12, -k2_ * t.s12};
}

Matrix3 EulerLagrangeModel::GravityStiffness(const Vector3& q) const {
  const AngleTrig t = MakeTrig(q[1], q[2]);
  Matrix3 k = Matrix3::Zero();
  k(1, 1) = -k1_ * t.c1 - k2_ * t.c12;
  k(1, 2) = k(2, 1) = -k2_ * t.c12;
  k(2, 2) = -k2_ * t.c12;
  return k;
}

double EulerLagrangeModel::KineticEnergy(const State& x) const {
  const Vector3 qd = x.tail<3>();
  return 0.5 * qd.dot(MassMatrix(x.head<3>()) * qd);
}

double EulerLagrangeModel::PotentialEnergy(const Vector3& q) const {
  const AngleTrig t = MakeTrig(q[1], q[2]);
  return k1_ * t.c1 + k2_ * t.c12;
}

double EulerLagrangeModel::TotalEnergy(const State& x) const {
  return KineticEnergy(x) + PotentialEnergy(x.head<3>());
}

double EulerLagrangeModel::DissipatedPower(const State& x) const {
  const Vector3 qd = x.tail<3>();
  return qd.dot(damping_ * qd);
}

Linearization EulerLagrangeModel::Linearize(Equilibrium eq) const {
  Linearization lin;
  lin.equilibrium = eq;
  lin.x_eq = EquilibriumState(eq);
  const Vector3 q = lin.x_eq.head<3>();
  const Matrix3 m_inv = MassMatrix(q).inverse();
  lin.A.topRightCorner<3, 3>().setIdentity();
  lin.A.bottomLeftCorner<3, 3>() = -m_inv * GravityStiffness(q);
  lin.A.bottomRightCorner<3, 3>() = -m_inv * damping_;
  lin.B.tail<3>() = m_inv.col(0);
  return lin;
}

}  // namespace cpdip
