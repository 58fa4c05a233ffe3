#pragma once
/// @file
/// Electrical equivalent circuits of the linearised CPDIP (the paper's
/// Section 2, Figure 2, Tables 2-3, eqs 19-23), and their SPICE netlists.
///
/// Both circuits are three meshes, one per body: mesh 1 the cart (its source
/// E is the force F, 1 V = 1 N), mesh 2 link 1, mesh 3 link 2. Mesh currents
/// i are velocities, capacitor charges q positions, coupled inductors the
/// mass matrix, capacitors the gravity stiffness, resistors the friction:
/// \f[ \dot q = i, \qquad L\,\dot i = -\mathrm{diag}(s_j / C_j)\, q - R\, i + s_E\, e_1 E, \f]
/// state \f$[q_1, q_2, q_3, i_1, i_2, i_3]\f$, so that
/// \f[ A = \begin{bmatrix} 0 & I \\ -L^{-1}\mathrm{diag}(s_j/C_j) & -L^{-1} R
///     \end{bmatrix}, \qquad B = \begin{bmatrix} 0 \\ s_E L^{-1} e_1 \end{bmatrix}. \f]
///
/// **The paper's circuit** (`CircuitMode::kPaper`): Table 2's elements, L1 =
/// m0, L2 = m1 l1^2, L3 = m2 l2^2, C1 virtual, C2 = 1/(m1 g l1), C3 = 1/(m2 g
/// l2), R = diag(c, b1, b2), the mutual inductances of the rig's [circuit]
/// section, charges [x, th1, th2] (Table 3). Its A, B are eqs 22-23 as
/// printed, which amounts to s = (+1, +1, -1) and s_E = -1 above (docs/paper.md
/// erratum 9).
///
/// **The exact circuit** (`CircuitMode::kExact`): charges \f$q_\sigma = [x,
/// \theta_1, \theta_1 + \theta_2]\f$, each the charge of one capacitor (the
/// gravity potential is a sum of one-charge energies in these coordinates).
/// With \f$T\f$ the map \f$q_\sigma = T q\f$ and \f$M^*, \partial G/\partial
/// q^*, D\f$ the mechanical matrices at the equilibrium,
/// \f[ L = T^{-T} M^* T^{-1}, \quad \mathrm{diag}(1/C_j) = T^{-T}\,\frac{\partial G}
///     {\partial q}^{\!*}\, T^{-1}, \quad R = T^{-T} D\, T^{-1}, \quad s = 1,\ s_E = 1, \f]
/// whose linear dynamics equal the mechanical linearisation exactly after
/// \f$x_{\mathrm{mech}} = \mathrm{diag}(T^{-1}, T^{-1})\, x_{\mathrm{circuit}}\f$.
/// C1 is infinite (the cart has no restoring force: no capacitor, mesh 1 is
/// closed through a short). Upright, C2 = -1/K1 and C3 = -1/K2 are negative: a
/// negative capacitor returns more energy than it stores at a given charge, the
/// electrical face of an unstable equilibrium, and only an active element (a
/// negative-impedance converter) realises it. The netlist draws it as a
/// behavioural voltage source V = q/C driven by the mesh's integrated current.
/// Hanging, every element is positive and the circuit is passive.

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "cpdip/core/types.hpp"
#include "cpdip/model/euler_lagrange.hpp"
#include "cpdip/model/rig.hpp"

namespace cpdip {

enum class CircuitMode { kPaper, kExact };
std::string_view ToString(CircuitMode mode);
/// "paper" or "exact"; throws InputError otherwise.
CircuitMode ParseCircuitMode(std::string_view name);

/// One circuit element as Table 2 lists it.
struct CircuitElement {
  std::string name;             ///< "L1", "C2", "m12", "R3", ...
  std::string expression;       ///< symbolic, in the rig's symbols
  std::optional<double> value;  ///< SI; empty for an infinite capacitor
  std::string unit;             ///< "H", "F", "Ohm" (and the mechanical reading in `meaning`)
  std::string meaning;          ///< what it is in the mechanics
};

/// A linear three-mesh circuit and its state-space model.
struct Circuit {
  CircuitMode mode = CircuitMode::kExact;
  Equilibrium equilibrium = Equilibrium::kUpright;
  Matrix3 inductance = Matrix3::Zero();  ///< L, symmetric (H)
  Vector3 elastance = Vector3::Zero();   ///< s_j / C_j (1/F); 0: no capacitor (C infinite)
  Matrix3 resistance = Matrix3::Zero();  ///< mesh resistance matrix R (Ohm)
  double source_sign = 1.0;              ///< s_E: +1 E drives mesh 1 forward, -1 reversed
  std::vector<CircuitElement> elements;  ///< the Table-2 view
  Matrix6 A = Matrix6::Zero();
  Vector6 B = Vector6::Zero();
  /// x_mech - x_eq = to_mechanical * x_circuit
  Matrix6 to_mechanical = Matrix6::Identity();
  std::vector<std::string> warnings;  ///< non-passive elements, printed-equation quirks

  /// The element called `name`; throws std::out_of_range if there is none.
  const CircuitElement& element(std::string_view name) const;
};

/// Sets c.A and c.B from the mesh description (inductance, elastance,
/// resistance, source_sign) by the formula at the top of this file; for the
/// paper's circuit this equals eqs 22-23 (tested), so element variations can
/// be studied without retyping them.
void RecomputeStateSpace(Circuit& c);

/// The paper's circuit: Table 2 from the rig, A and B typed in from eqs 22-23.
Circuit PaperCircuit(const Rig& rig);

/// The exact circuit about `eq` (see the file comment).
Circuit ExactCircuit(const EulerLagrangeModel& model, Equilibrium eq);

/// What a transient analysis in the netlist does.
struct SpiceTransient {
  double t_stop_s = 0.5;
  double t_step_s = 1e-3;                      ///< output grid (ngspice `linearize`)
  double source_e = 0.0;                       ///< the constant source voltage E from t = 0 (V = N)
  std::string output_file = "cpdip_tran.txt";  ///< written by ngspice's wrdata
  /// the netlist's .options line: tight but attainable tolerances (at reltol
  /// 1e-9 ngspice gives up on these lightly damped meshes: "timestep too small")
  std::string options = "reltol=1e-8 abstol=1e-12 vntol=1e-9";
  double max_step_s = 1e-5;  ///< the transient's largest internal step
};

/// An ngspice netlist of `circuit` started at the circuit state `x0`
/// ([q1, q2, q3, i1, i2, i3]). Each mesh's charge is measured by an integrator
/// (a current-controlled current source into a 1 F capacitor, node `q1`..`q3`)
/// and its current by a zero-volt source `vs1`..`vs3`; the batch run writes
/// columns t, q1, t, q2, t, q3, t, i1, t, i2, t, i3 on the output grid. Each
/// capacitor, of either sign, is the behavioural source V = q/C of its mesh's
/// charge node, so that the charge is one state (the integrator's) and the
/// `uic` start is consistent with the inductors' initial currents.
/// Throws InputError where no SPICE element can represent the circuit (a
/// non-positive self-inductance).
std::string SpiceNetlist(const Circuit& circuit, const Vector6& x0, const SpiceTransient& tran);

}  // namespace cpdip
