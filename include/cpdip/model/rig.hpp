#pragma once
/// @file
/// The physical description of one cart-pole double inverted pendulum (CPDIP).
///
/// A Rig is constant data (Pinocchio's Model, MuJoCo's mjModel): models and
/// simulators take it by `const Rig&` and never edit it; an estimator returns a
/// new Rig. Every number is SI: kg, m, s, rad, N.
///
/// Geometry (see docs/CONVENTIONS.md): the cart moves along x (positive to the
/// right); link 1 turns about a pivot on the cart, its angle th1 measured from
/// the *upward* vertical, counter-clockwise positive; link 2 turns about the
/// elbow at the far end of link 1, its angle th2 measured *relative to link 1*.
///
/// The fields of every rig-file section, with their meaning, unit and valid
/// range, are described once in RigSchema(); the rig-file loader, the printer
/// of `cpdip params` and Violations() all read that table, so a section is added
/// by adding a struct member and a SectionSpec, without touching the others.

#include <algorithm>
#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "cpdip/core/schema.hpp"

namespace cpdip {

/// How joint friction enters the equations of motion (generalised forces
/// \f$\tau_f = -D\,\dot q\f$).
enum class FrictionModel {
  /// docs/paper.md erratum 2: each damper acts on its own joint's rate,
  /// \f$D = \mathrm{diag}(c, b_1, b_2)\f$ (Rayleigh function
  /// \f$\tfrac12(c\dot x^2 + b_1\dot\theta_1^2 + b_2\dot\theta_2^2)\f$). Default.
  kPhysical,
  /// The paper's eq 5 read literally, as if both angles were absolute:
  /// \f$D = \begin{bmatrix} c&0&0\\0&b_1+b_2&-b_2\\0&-b_2&b_2\end{bmatrix}\f$.
  /// Kept for comparison with the paper; it is still dissipative (D is PSD).
  kPaper,
};

/// The cart on its rail.
struct CartParams {
  double mass_kg = 0.0;             ///< m0, mass of the cart, kg (> 0)
  double friction_n_s_per_m = 0.0;  ///< c, viscous friction cart-rail, N s/m (>= 0)
  /// Fc, Coulomb (sliding) friction of the rail, N (>= 0; 0: none): -Fc sign(xd) while moving
  double coulomb_friction_n = 0.0;
  /// Fs, static friction (stiction), N: a cart at rest stays at rest while the
  /// force it needs to stay there is at most this; 0: equal to Fc
  double static_friction_n = 0.0;
  /// whether the rail has friction beyond viscous (a hybrid stick-slip model)
  bool HasRailFriction() const { return coulomb_friction_n > 0.0 || static_friction_n > 0.0; }
  double StaticLimit() const {
    return static_friction_n > 0.0 ? static_friction_n : coulomb_friction_n;
  }
};

/// One rigid link (pendulum arm).
struct LinkParams {
  double mass_kg = 0.0;  ///< m_i, kg (> 0)
  double com_m =
      0.0;  ///< l_i, pivot to centre of mass, m (0 <= l_i <= length; 0 needs inertia > 0)
  double length_m = 0.0;                ///< Lp_i, pivot to the far end (elbow for link 1), m
  double inertia_kg_m2 = 0.0;           ///< I_i, moment of inertia about the centre of mass, kg m^2
  double friction_n_m_s_per_rad = 0.0;  ///< b_i, viscous friction of the joint, N m s/rad
};

/// Elements of the paper's equivalent circuit (Table 2) that do not follow
/// from the mechanics: the paper prints the mutual inductances without their
/// coupling factors, and the cart's capacitor is virtual (eqs 10-11).
struct CircuitParams {
  double virtual_capacitance_f = 1e9;  ///< C1, the cart's virtual capacitor, F (> 0)
  double m12_h = 0.0514;               ///< mutual inductance cart - link 1, H
  double m13_h = 0.0;                  ///< mutual inductance cart - link 2, H
  double m23_h = 0.0026;               ///< mutual inductance link 1 - link 2, H
};

/// The three incremental encoders (the paper's Section 4).
struct EncoderParams {
  std::int64_t cart_counts_per_rev = 1024;   ///< lines per revolution of the cart encoder
  std::int64_t link1_counts_per_rev = 1000;  ///< lines per revolution, link 1
  std::int64_t link2_counts_per_rev = 3000;  ///< lines per revolution, link 2
  bool quadrature = true;                    ///< x4 decoding: 4 counts per line
  double cart_travel_per_rev_m = 0.05;  ///< belt travel per encoder revolution (not in the paper)
  /// Where each link's encoder reads 0 counts (an incremental encoder
  /// counts from where the rig was switched on): link 1 upright (th1 = 0)
  /// or hanging (th1 = pi); link 2 upright or hanging as an absolute
  /// direction, so th2 = 0 at zero counts when both agree and pi when not.
  bool link1_zero_hanging = false;
  bool link2_zero_hanging = false;
  /// The counts to add to each encoder's (cart, link 1, link 2) for the
  /// convention's zero: half a turn where a zero is the other way up.
  /// Whole counts, exact: Violations refuses an odd count per turn there.
  std::array<double, 3> ZeroCounts() const;
};

/// The velocity estimators: eq 32's derivative filters
/// H(s) = Wc^2 s / (s^2 + 2 zeta Wc s + Wc^2), Wc = 2 pi fc.
struct FilterParams {
  double cart_cutoff_hz = 50.0;
  double link_cutoff_hz = 10.0;
  double damping = 0.9;
};

/// How the control voltage becomes a force on the cart.
enum class ActuatorModel {
  kForce,  ///< F = gain * u (the paper's circuit: E = u, 1 N per V)
  kSpeed,  ///< the servo drive in speed mode: F = loop_gain (speed_gain * u - xd)
};
struct ActuatorParams {
  double max_voltage_v = 10.0;   ///< the command saturates at +-this
  double newton_per_volt = 1.0;  ///< force mode: N per V
  ActuatorModel model = ActuatorModel::kForce;
  double speed_per_volt = 0.1;    ///< speed mode: commanded cart speed, m/s per V
  double speed_loop_gain = 30.0;  ///< speed mode: drive stiffness, N s/m
  /// the drive's largest force either way, N (its current limit); the default
  /// 1e6 N limits nothing a rig of this size reaches
  double force_limit_n = 1e6;
  /// the drive's first-order lag, s (0: none): the voltage the drive acts on,
  /// v, follows the command u as dv/dt = (u - v) / lag_s, and the force is
  /// Force(v, xd); in either mode (a current loop's or an input filter's
  /// bandwidth, 1 / (2 pi lag_s) Hz)
  double lag_s = 0.0;
  /// the drive's dead time, s (0: none): a command takes effect this much
  /// after it is written, a whole number of the run's periods (checked where
  /// the period is known: a simulation, `plant serve`); the simulator's one
  /// delay line, which a scenario's `drive_delay` adds to
  double delay_s = 0.0;
  /// The force on the cart, N, for a command (V) and the cart speed (m/s):
  /// force mode newton_per_volt * u; speed mode, a proportional velocity loop,
  /// speed_loop_gain * (speed_per_volt * u - xd); either limited to
  /// +-force_limit_n (plant/actuator.hpp's Actuator, the controller's EKF).
  double Force(double volts, double cart_speed) const noexcept {
    const double f = model == ActuatorModel::kSpeed
                         ? speed_loop_gain * (speed_per_volt * volts - cart_speed)
                         : newton_per_volt * volts;
    return std::clamp(f, -force_limit_n, force_limit_n);
  }
};

/// The rail the cart runs on.
struct RailParams {
  /// the cart's travel either way from the rail's centre (x = 0) to its end
  /// stop, m; the simulator's fall verdict and the swing-up planner's bound
  double half_travel_m = 0.5;
};

/// A complete rig.
struct Rig {
  std::string name;               ///< free text, non-empty
  double gravity_m_per_s2 = 0.0;  ///< g, m/s^2
  CartParams cart;
  LinkParams link1;  ///< the bottom link, pivot on the cart
  LinkParams link2;  ///< the top link, pivot at link 1's far end
  FrictionModel friction_model = FrictionModel::kPhysical;
  CircuitParams circuit;    ///< optional section [circuit]
  EncoderParams encoders;   ///< optional section [encoders]
  FilterParams filters;     ///< optional section [filters]
  ActuatorParams actuator;  ///< optional section [actuator]
  RailParams rail;          ///< optional section [rail]
  /// Decisions taken where the source of the numbers was silent, printed with
  /// every result that depends on them.
  std::vector<std::string> assumptions;
};

/// The paper's rig (Yaren & Kizir) with the decisions of docs/paper.md: Lp1 =
/// 0.32 m, point masses, g = 9.80665 m/s^2, the physical friction model.
Rig DefaultRig();

// ---------------------------------------------------------------------------
// The schema: what each rig-file key means and which values it accepts.

/// One key of a rig file: what it holds (core/schema.hpp) and the Rig member
/// it reads and sets.
struct FieldSpec : FieldInfo {
  FieldValue (*get)(const Rig&) = nullptr;
  void (*set)(Rig&, const FieldValue&) = nullptr;
};

/// One table of a rig file; the root table has an empty name.
struct SectionSpec {
  std::string_view name;  ///< "" for the root, "cart", "link1", ...
  std::string_view meaning;
  bool required = true;  ///< optional sections take DefaultRig()'s values when absent
  std::span<const FieldSpec> fields;
};

/// All sections, root first, in the order a rig file prints them.
std::span<const SectionSpec> RigSchema();

/// "link1.com" for a field of a named section, "gravity" for the root.
std::string QualifiedKey(const SectionSpec& section, const FieldSpec& field);

/// The numeric field whose qualified key is `key` ("link1.com"); nullptr
/// when there is none (an unknown key, or one that is not a number).
const FieldSpec* FindNumberField(std::string_view key);

/// One thing wrong with a rig: which key, which value, what was expected.
struct RigViolation {
  std::string key;       ///< qualified key, e.g. "link1.com"
  std::string value;     ///< the offending value as text
  std::string expected;  ///< what would have been accepted
};

/// Every range and consistency problem of a rig (empty when it is valid).
/// Checks each field against its FieldSpec range, then the combinations a
/// single field cannot see (a centre of mass beyond its link's length).
std::vector<RigViolation> Violations(const Rig& rig);

/// Throws InputError listing Violations(rig), prefixed by `source` (a file
/// name or "built-in rig"), when there are any.
void Validate(const Rig& rig, std::string_view source);

std::string_view ToString(FrictionModel model);

}  // namespace cpdip
