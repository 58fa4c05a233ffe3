#include "cpdip/model/brayton_moser.hpp"

#include <fmt/format.h>

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <cmath>
#include <numbers>

namespace cpdip {
namespace {

constexpr double kHalfPi = std::numbers::pi / 2.0;

}  // namespace

BraytonMoserModel::BraytonMoserModel(const Rig& rig)
    : el_(rig),
      c1_(rig.circuit.virtual_capacitance_f),
      k1_(rig.gravity_m_per_s2 *
          (rig.link1.mass_kg * rig.link1.com_m + rig.link2.mass_kg * rig.link1.length_m)),
      k2_(rig.gravity_m_per_s2 * rig.link2.mass_kg * rig.link2.com_m),
      damping_(el_.DampingMatrix()) {
  if (!(k1_ > 0.0) || !(k2_ > 0.0)) {
    throw InputError(fmt::format(
        "rig \"{}\": the Brayton-Moser form needs gravity > 0 and links whose centres of mass "
        "are off their pivots (K1 = {} N m, K2 = {} N m): the capacitor voltages -K sin(angle) "
        "would not determine the angles",
        rig.name, FormatNumber(k1_), FormatNumber(k2_)));
  }
}

Matrix3 BraytonMoserModel::ChargeMap() {
  Matrix3 t;
  t << 1, 0, 0, 0, 1, 0, 0, 1, 1;
  return t;
}

BmState BraytonMoserModel::FromMechanical(const State& x) const {
  if (!x.allFinite()) throw BmDomainError("state: every entry must be finite");
  const double th1 = x[1], th12 = x[1] + x[2];
  if (!(std::abs(th1) < kHalfPi)) {
    throw BmDomainError(fmt::format(
        "th1 = {} rad is outside the Brayton-Moser domain |th1| < pi/2 (the arcsine of eq 13 "
        "inverts -K1 sin th1 only there)",
        FormatNumber(th1)));
  }
  if (!(std::abs(th12) < kHalfPi)) {
    throw BmDomainError(fmt::format(
        "th1 + th2 = {} rad is outside the Brayton-Moser domain |th1 + th2| < pi/2 (the arcsine "
        "of eq 13 inverts -K2 sin(th1 + th2) only there)",
        FormatNumber(th12)));
  }
  BmState z;
  z.i = x.tail<3>();
  z.v << x[0] / c1_, -k1_ * std::sin(th1), -k2_ * std::sin(th12);
  return z;
}

Vector3 BraytonMoserModel::Configuration(const Vector3& v) const {
  if (!v.allFinite()) throw BmDomainError("v_sigma: every entry must be finite");
  if (!(std::abs(v[1]) < k1_) || !(std::abs(v[2]) < k2_)) {
    throw BmDomainError(fmt::format(
        "v_sigma = [{}, {}, {}] is outside the Brayton-Moser domain |v2| < K1 = {} N m, |v3| < "
        "K2 = {} N m",
        FormatNumber(v[0]), FormatNumber(v[1]), FormatNumber(v[2]), FormatNumber(k1_),
        FormatNumber(k2_)));
  }
  // q_sigma = [C1 v1, arcsin(-v2/K1), arcsin(-v3/K2)], q = T^{-1} q_sigma
  const double th1 = std::asin(-v[1] / k1_);
  const double th12 = std::asin(-v[2] / k2_);
  return {c1_ * v[0], th1, th12 - th1};
}

State BraytonMoserModel::ToMechanical(const BmState& z) const {
  State x;
  x << Configuration(z.v), z.i;
  return x;
}

Vector3 BraytonMoserModel::Capacitances(const Vector3& v) const {
  // dq_sigma/dv_sigma, eq 14 with the sign of the arcsine's derivative
  return {c1_, -1.0 / std::sqrt(k1_ * k1_ - v[1] * v[1]),
          -1.0 / std::sqrt(k2_ * k2_ - v[2] * v[2])};
}

double BraytonMoserModel::MixedPotential(const BmState& z, double source_e) const {
  return source_e * z.i[0] - 0.5 * z.i.dot(damping_ * z.i) - z.i.dot(ChargeMap().transpose() * z.v);
}

Vector6 BraytonMoserModel::MixedPotentialGradient(const BmState& z, double source_e) const {
  Vector6 g;
  g.head<3>() = -damping_ * z.i - ChargeMap().transpose() * z.v;
  g[0] += source_e;
  g.tail<3>() = -ChargeMap() * z.i;
  return g;
}

Matrix6 BraytonMoserModel::Q(const BmState& z) const {
  const Vector3 q = Configuration(z.v);
  const std::array<Matrix3, 3> dm = el_.MassMatrixDerivatives(q);
  Matrix3 dbar;
  for (int k = 0; k < 3; ++k) dbar.col(k) = dm[k] * z.i;
  const Matrix3 dhat = 0.5 * dbar.transpose();
  const Matrix3 c = Capacitances(z.v).asDiagonal();
  Matrix6 out = Matrix6::Zero();
  out.topLeftCorner<3, 3>() = -el_.MassMatrix(q);
  out.topRightCorner<3, 3>() = -(dbar - dhat) * ChargeMap().inverse() * c;
  out.bottomRightCorner<3, 3>() = c;
  return out;
}

BmState BraytonMoserModel::Derivative(const BmState& z, double source_e) const {
  // -Q zdot = grad P; Q is block upper-triangular, so solve the v block first
  const Matrix6 q = Q(z);
  const Vector6 g = MixedPotentialGradient(z, source_e);
  BmState d;
  d.v = -g.tail<3>().cwiseQuotient(q.bottomRightCorner<3, 3>().diagonal());
  // -Q11 di - Q12 dv = g_i  =>  (-Q11) di = g_i + Q12 dv
  d.i = (-q.topLeftCorner<3, 3>()).llt().solve(g.head<3>() + q.topRightCorner<3, 3>() * d.v);
  return d;
}

State BraytonMoserModel::MechanicalDerivative(const State& x, double force_n) const {
  const BmState d = Derivative(FromMechanical(x), force_n);
  State xd;
  xd << x.tail<3>(), d.i;
  return xd;
}

}  // namespace cpdip
