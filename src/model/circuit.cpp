#include "cpdip/model/circuit.hpp"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <cmath>
#include <stdexcept>

#include "cpdip/core/error.hpp"
#include "cpdip/model/brayton_moser.hpp"

namespace cpdip {
namespace {}  // namespace

// A, B of  qdot = i,  L idot = -diag(elastance) q - R i + s_E e1 E
void RecomputeStateSpace(Circuit& c) {
  const Matrix3 l_inv = c.inductance.inverse();
  c.A.setZero();
  c.A.topRightCorner<3, 3>().setIdentity();
  c.A.bottomLeftCorner<3, 3>() = -l_inv * c.elastance.asDiagonal();
  c.A.bottomRightCorner<3, 3>() = -l_inv * c.resistance;
  c.B.setZero();
  c.B.tail<3>() = c.source_sign * l_inv.col(0);
  c.A.array() += 0.0;  // -0 (from -L^-1 times a zero elastance) prints as 0
}

namespace {

// warnings for what no passive network of coupled inductors can be
void PassivityWarnings(Circuit& c) {
  const Eigen::SelfAdjointEigenSolver<Matrix3> eig(c.inductance);
  if (eig.eigenvalues().minCoeff() <= 0.0) {
    c.warnings.push_back(fmt::format(
        "the inductance matrix is not positive definite (eigenvalues {:.4g}, {:.4g}, {:.4g} H): "
        "no passive network of coupled inductors has it, and it is not a mass matrix",
        eig.eigenvalues()[0], eig.eigenvalues()[1], eig.eigenvalues()[2]));
  }
  constexpr std::array<std::array<int, 2>, 3> kPairs = {{{0, 1}, {0, 2}, {1, 2}}};
  for (const auto& [a, b] : kPairs) {
    const double m = c.inductance(a, b);
    if (m == 0.0) continue;
    const double k = m / std::sqrt(c.inductance(a, a) * c.inductance(b, b));
    if (std::abs(k) >= 1.0) {
      c.warnings.push_back(fmt::format(
          "coupling factor k{0}{1} = m{0}{1} / sqrt(L{0} L{1}) = {2:.6g}: |k| >= 1 is impossible "
          "for real coupled inductors (eq 18 requires 0 <= k <= 1)",
          a + 1, b + 1, k));
    }
  }
}

std::string Num(double v) { return fmt::format("{:.6g}", v); }

}  // namespace

std::string_view ToString(CircuitMode mode) {
  return mode == CircuitMode::kPaper ? "paper" : "exact";
}

CircuitMode ParseCircuitMode(std::string_view name) {
  if (name == "paper") return CircuitMode::kPaper;
  if (name == "exact") return CircuitMode::kExact;
  throw InputError(fmt::format(
      "circuit mode \"{}\": expected \"paper\" (Table 2, eqs 22-23 as printed) or \"exact\" (the "
      "circuit whose dynamics equal the mechanical linearisation)",
      name));
}

const CircuitElement& Circuit::element(std::string_view name) const {
  for (const CircuitElement& e : elements) {
    if (e.name == name) return e;
  }
  throw std::out_of_range(fmt::format("no circuit element {}", name));
}

Circuit PaperCircuit(const Rig& rig) {
  Validate(rig, "rig \"" + rig.name + "\"");
  const double g = rig.gravity_m_per_s2;
  const double m0 = rig.cart.mass_kg, m1 = rig.link1.mass_kg, m2 = rig.link2.mass_kg;
  const double l1 = rig.link1.com_m, l2 = rig.link2.com_m;
  // Table 2
  const double L1 = m0, L2 = m1 * l1 * l1, L3 = m2 * l2 * l2;
  const double C1 = rig.circuit.virtual_capacitance_f;
  const double C2 = 1.0 / (m1 * g * l1), C3 = 1.0 / (m2 * g * l2);
  const double R1 = rig.cart.friction_n_s_per_m, R2 = rig.link1.friction_n_m_s_per_rad,
               R3 = rig.link2.friction_n_m_s_per_rad;
  const double m12 = rig.circuit.m12_h, m13 = rig.circuit.m13_h, m23 = rig.circuit.m23_h;

  Circuit c;
  c.mode = CircuitMode::kPaper;
  c.equilibrium = Equilibrium::kUpright;
  c.inductance << L1, m12, m13, m12, L2, m23, m13, m23, L3;
  c.elastance << 1.0 / C1, 1.0 / C2, -1.0 / C3;  // eq 22's third column: +q3/C3
  c.resistance = Vector3(R1, R2, R3).asDiagonal();
  c.source_sign = -1.0;  // eq 23 enters the input as -E
  c.elements = {
      {"L1", "m0", L1, "H", "cart mass (kg)"},
      {"L2", "m1 l1^2", L2, "H", "link 1 inertia about its pivot, link 2 left out (kg m^2)"},
      {"L3", "m2 l2^2", L3, "H", "link 2 inertia about the elbow (kg m^2)"},
      {"C1", "~inf (virtual)", C1, "F", "the cart's virtual capacitor"},
      {"C2", "1/(m1 g l1)", C2, "F", "inverse gravity stiffness of link 1 alone (rad/(N m))"},
      {"C3", "1/(m2 g l2)", C3, "F", "inverse gravity stiffness of link 2 (rad/(N m))"},
      {"R1", "c", R1, "Ohm", "cart friction (N s/m)"},
      {"R2", "b1", R2, "Ohm", "joint 1 friction (N m s/rad)"},
      {"R3", "b2", R3, "Ohm", "joint 2 friction (N m s/rad)"},
      {"m12", "k12 sqrt(L1 L2)", m12, "H", "from the rig's [circuit] section (printed 0.0514)"},
      {"m13", "k13 sqrt(L1 L3)", m13, "H", "from the rig's [circuit] section (printed 0)"},
      {"m23", "k23 sqrt(L2 L3)", m23, "H", "from the rig's [circuit] section (printed 0.0026)"},
  };

  // eqs 22-23 as printed, Z = L1 m23^2 + L2 m13^2 + L3 m12^2 - 2 m12 m13 m23 - L1 L2 L3
  const double z =
      L1 * m23 * m23 + L2 * m13 * m13 + L3 * m12 * m12 - 2 * m12 * m13 * m23 - L1 * L2 * L3;
  if (z == 0.0) {
    throw InputError(
        "the paper's circuit: Z of eq 22 is zero (the inductance matrix is singular); change "
        "[circuit] m12, m13 or m23");
  }
  Matrix6& a = c.A;
  a.setZero();
  a(0, 3) = a(1, 4) = a(2, 5) = 1.0;
  a(3, 0) = (L2 * L3 - m23 * m23) / (C1 * z);
  a(3, 1) = (m13 * m23 - L3 * m12) / (C2 * z);
  a(3, 2) = (L2 * m13 - m12 * m23) / (C3 * z);
  a(3, 3) = R1 * (L2 * L3 - m23 * m23) / z;
  a(3, 4) = R2 * (m13 * m23 - L3 * m12) / z;
  a(3, 5) = R3 * (m12 * m23 - L2 * m13) / z;
  a(4, 0) = (m13 * m23 - L3 * m12) / (C1 * z);
  a(4, 1) = (L1 * L3 - m13 * m13) / (C2 * z);
  a(4, 2) = (L1 * m23 - m12 * m13) / (C3 * z);
  a(4, 3) = R1 * (m13 * m23 - L3 * m12) / z;
  a(4, 4) = R2 * (L1 * L3 - m13 * m13) / z;
  a(4, 5) = R3 * (m12 * m13 - L1 * m23) / z;
  a(5, 0) = (m12 * m23 - L2 * m13) / (C1 * z);
  a(5, 1) = (m12 * m13 - L1 * m23) / (C2 * z);
  a(5, 2) = (m12 * m12 - L1 * L2) / (C3 * z);
  a(5, 3) = R1 * (m12 * m23 - L2 * m13) / z;
  a(5, 4) = R2 * (m12 * m13 - L1 * m23) / z;
  a(5, 5) = R3 * (L1 * L2 - m12 * m12) / z;
  c.B << 0, 0, 0, (L2 * L3 - m23 * m23) / z, (m13 * m23 - L3 * m12) / z, (m12 * m23 - L2 * m13) / z;

  PassivityWarnings(c);
  c.warnings.push_back(
      "eqs 22-23 as printed: the third capacitor enters with the opposite sign (V_L3 = +V_C3, "
      "eq 19) and the source as -E (docs/paper.md erratum 9)");
  c.warnings.push_back(fmt::format(
      "Table 2 is not the mechanical model: L1 = m0 leaves out the links' masses, L2 = m1 l1^2 "
      "leaves out link 2 (m2 Lp1^2), m13 = 0 drops the cart-link-2 coupling, C2 = 1/(m1 g l1) "
      "leaves out link 2's weight at the elbow; compare `cpdip circuit --mode exact`"));
  return c;
}

Circuit ExactCircuit(const EulerLagrangeModel& model, Equilibrium eq) {
  const State x_eq = EquilibriumState(eq);
  const Vector3 q = x_eq.head<3>();
  const Matrix3 t = BraytonMoserModel::ChargeMap();
  const Matrix3 t_inv = t.inverse();
  const Matrix3 l = t_inv.transpose() * model.MassMatrix(q) * t_inv;
  const Matrix3 k = t_inv.transpose() * model.GravityStiffness(q) * t_inv;
  const Matrix3 r = t_inv.transpose() * model.DampingMatrix() * t_inv;

  Circuit c;
  c.mode = CircuitMode::kExact;
  c.equilibrium = eq;
  c.inductance = 0.5 * (l + l.transpose());  // symmetric to the last bit
  // in the charges q_sigma the gravity stiffness is diagonal: one capacitor per charge
  c.elastance = k.diagonal();
  c.resistance = 0.5 * (r + r.transpose());
  c.source_sign = 1.0;
  c.to_mechanical.setZero();
  c.to_mechanical.topLeftCorner<3, 3>() = t_inv;
  c.to_mechanical.bottomRightCorner<3, 3>() = t_inv;
  RecomputeStateSpace(c);

  const auto cap = [&](int j) -> std::optional<double> {
    if (c.elastance[j] == 0.0) return std::nullopt;
    return 1.0 / c.elastance[j];
  };
  const bool up1 = std::cos(q[1]) > 0, up12 = std::cos(q[1] + q[2]) > 0;
  // the expressions carry cos(th1*) = +-1 and cos(th1* + th2*) = +-1 as signs
  const auto sign = [](bool up, std::string_view negative) {
    return up ? std::string(negative) : std::string(negative.substr(1));
  };
  const double r_shared = -c.resistance(1, 2);
  c.elements = {
      {"L1", "m0 + m1 + m2", l(0, 0), "H", "total mass (kg)"},
      {"L2", "m1 l1^2 + I1 + m2 Lp1^2", l(1, 1), "H",
       "link 1 with link 2's mass at the elbow, about the pivot (kg m^2)"},
      {"L3", "m2 l2^2 + I2", l(2, 2), "H", "link 2 about the elbow (kg m^2)"},
      {"C1", "inf (no capacitor)", cap(0), "F", "the cart has no restoring force"},
      {"C2", sign(up1, "-1/(g (m1 l1 + m2 Lp1))"), cap(1), "F",
       up1 ? "negative: link 1's weight tips it over (active element)"
           : "link 1's weight pulls it back (rad/(N m))"},
      {"C3", sign(up12, "-1/(g m2 l2)"), cap(2), "F",
       up12 ? "negative: link 2's weight tips it over (active element)"
            : "link 2's weight pulls it back (rad/(N m))"},
      {"R1", "c", c.resistance(0, 0), "Ohm", "cart friction, mesh 1 (N s/m)"},
      {"R2", "R22 + R23 (b1)", c.resistance(1, 1) - r_shared, "Ohm",
       "mesh 2 alone: joint 1's damper"},
      {"R3", "-R23 (b2)", r_shared, "Ohm",
       "shared by meshes 2 and 3 (carries i2 - i3): the elbow damper on th2d = i3 - i2"},
      {"R4", "R33 + R23 (0)", c.resistance(2, 2) - r_shared, "Ohm", "mesh 3 alone"},
      {"m12", sign(up1, "-(m1 l1 + m2 Lp1)"), l(0, 1), "H", "cart - link 1 (kg m)"},
      {"m13", sign(up12, "-m2 l2"), l(0, 2), "H", "cart - link 2 (kg m)"},
      {"m23", sign(up1 != up12, "-m2 Lp1 l2"), l(1, 2), "H", "link 1 - link 2 (kg m^2)"},
  };
  PassivityWarnings(c);
  for (int j = 1; j < 3; ++j) {
    if (c.elastance[j] < 0.0) {
      c.warnings.push_back(fmt::format(
          "C{} = {} F < 0: a negative capacitor, an active element (the equilibrium is unstable "
          "in this mesh); the SPICE netlist realises it as a behavioural source V = q/C",
          j + 1, Num(1.0 / c.elastance[j])));
    }
  }
  if (c.element("R4").value.value_or(0.0) < 0.0 || r_shared < 0.0) {
    c.warnings.push_back(
        "a negative resistance: friction_model = \"paper\" (eq 5 applied to the relative angle) "
        "becomes a negative resistor in these meshes");
  }
  return c;
}

std::string SpiceNetlist(const Circuit& c, const Vector6& x0, const SpiceTransient& tran) {
  for (int j = 0; j < 3; ++j) {
    if (!(c.inductance(j, j) > 0.0)) {
      throw InputError(fmt::format("SPICE: L{} = {} H: an inductor must be positive", j + 1,
                                   Num(c.inductance(j, j))));
    }
  }
  if (!x0.allFinite() || !(tran.t_stop_s > 0.0) || !(tran.t_step_s > 0.0) ||
      !(tran.t_step_s <= tran.t_stop_s) || !std::isfinite(tran.source_e)) {
    throw InputError(
        "SPICE: the initial state, the source and the times must be finite, with "
        "0 < t_step <= t_stop");
  }
  std::string n;
  n += fmt::format("* cpdip: {} equivalent circuit of the CPDIP about the {} equilibrium\n",
                   ToString(c.mode), ToString(c.equilibrium));
  n += "* units: H = kg (or kg m, kg m^2), F = 1/(N/m) or rad/(N m), Ohm = N s/m or N m s/rad,\n"
       "* V = N (or N m), A = m/s (or rad/s), C = m (or rad)\n";
  for (const std::string& w : c.warnings) n += "* warning: " + w + "\n";

  const double r_shared = -c.resistance(1, 2);
  const bool shared = r_shared != 0.0;
  const std::array<double, 3> r_own = {c.resistance(0, 0), c.resistance(1, 1) - r_shared,
                                       c.resistance(2, 2) - r_shared};
  for (int j = 0; j < 3; ++j) {
    const int m = j + 1;
    // the chain of mesh m, from `from` to `to`
    const std::string from = (m == 3 && shared) ? "s" : "0";
    const std::string to = (m == 2 && shared) ? "s" : "0";
    n += fmt::format("* mesh {}\n", m);
    std::string node = from;
    const auto next = [&](const std::string& tag) { return fmt::format("m{}{}", m, tag); };
    if (m == 1) {
      n += fmt::format("VE {} {} DC {}\n", next("e"), node,
                       fmt::format("{:.17g}", c.source_sign * tran.source_e));
      node = next("e");
    }
    n += fmt::format("Vs{} {} {} DC 0\n", m, node, next("a"));
    n += fmt::format("L{} {} {} {:.17g} IC={:.17g}\n", m, next("a"), next("b"), c.inductance(j, j),
                     x0[3 + j]);
    node = next("b");
    if (r_own[j] != 0.0) {
      n += fmt::format("R{} {} {} {:.17g}\n", m, node, next("c"), r_own[j]);
      node = next("c");
    }
    const double e = c.elastance[j];
    const std::string end = to;
    // every capacitor is the voltage q/C of its mesh's charge node: one state
    // per mesh. A real capacitor beside the charge meter holds the charge
    // twice, and under `uic` ngspice starts such a loop with mesh currents of
    // tens of amperes against the inductors' IC=0 (then "timestep too small":
    // the hanging circuit, as seen while fixing issue 16)
    if (e != 0.0) {
      n += fmt::format("* C{} = {:.6g} F{}: V = q/C from the charge node q{}\n", m, 1.0 / e,
                       e < 0.0 ? " < 0, an active element" : "", m);
      n += fmt::format("BC{} {} {} V = {:.17g} * V(q{})\n", m, node, end, e, m);
    } else {
      n += fmt::format("Vshort{} {} {} DC 0\n", m, node, end);
    }
    // charge meter: q_m(t) = q_m(0) + integral of i_m
    n += fmt::format("Fq{} 0 q{} Vs{} 1\nCq{} q{} 0 1 IC={:.17g}\nRq{} q{} 0 1e18\n", m, m, m, m, m,
                     x0[j], m, m);
  }
  if (shared) n += fmt::format("Rshared s 0 {:.17g}\n", r_shared);
  constexpr std::array<std::array<int, 2>, 3> kPairs = {{{0, 1}, {0, 2}, {1, 2}}};
  for (const auto& [a, b] : kPairs) {
    const double mab = c.inductance(a, b);
    if (mab == 0.0) continue;
    const double k = mab / std::sqrt(c.inductance(a, a) * c.inductance(b, b));
    n += fmt::format("K{}{} L{} L{} {:.17g}\n", a + 1, b + 1, a + 1, b + 1, k);
  }
  const double tmax = std::min(tran.t_step_s, tran.max_step_s);
  n += ".options " + tran.options + "\n";
  n += ".control\n";
  n += fmt::format("tran {:.17g} {:.17g} 0 {:.17g} uic\n", tran.t_step_s, tran.t_stop_s, tmax);
  n += fmt::format("linearize v(q1) v(q2) v(q3) i(vs1) i(vs2) i(vs3)\n");
  n += fmt::format("wrdata {} v(q1) v(q2) v(q3) i(vs1) i(vs2) i(vs3)\n", tran.output_file);
  n += "quit\n.endc\n.end\n";
  return n;
}

}  // namespace cpdip
