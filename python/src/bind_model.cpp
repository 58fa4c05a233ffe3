// cpdip.Model: the Euler-Lagrange model, its energy and linearisation, the
// Brayton-Moser form, and the two equivalent circuits with their netlists.

#include <fmt/format.h>

#include "common.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/docs/circuit.hpp"
#include "cpdip/model/brayton_moser.hpp"
#include "cpdip/model/circuit.hpp"
#include "cpdip/model/euler_lagrange.hpp"
#include "cpdip/numerics/spectral.hpp"
#include "cpdip/plant/derivatives.hpp"

namespace cpdip::py {
namespace {

using Rows = pyb::array_t<double, pyb::array::c_style | pyb::array::forcecast>;

// The model's state on one state (6,) or on many (N, 6), with a force each
// (a number, or N of them): `f(x, F)` per state, a 6-vector out.
// `many` (optional): the model whose Derivatives does all N rows at once
template <class F>
pyb::array_t<double> PerState(const pyb::object& x_in, const pyb::object& force_in,
                              std::string_view what, F&& f,
                              const EulerLagrangeModel* many = nullptr) {
  Rows x;
  try {
    x = Rows::ensure(x_in);
  } catch (const pyb::error_already_set&) {
  }
  if (!x) throw InputError(fmt::format("{}: x: expected numbers", what));
  if (x.ndim() == 1) {
    if (x.shape(0) != 6) {
      throw InputError(fmt::format(
          "{}: x: expected 6 numbers [x, th1, th2, xd, th1d, th2d] or an (N, 6) array, got {}",
          what, x.shape(0)));
    }
    const State s = Eigen::Map<const State>(x.data());
    if (!s.allFinite()) throw InputError(fmt::format("{}: x: expected finite numbers", what));
    const double force = ToFinite(force_in, fmt::format("{}: F", what));
    pyb::array_t<double> out(6);
    Eigen::Map<State>(out.mutable_data()) = f(s, force);
    return out;
  }
  if (x.ndim() != 2 || x.shape(1) != 6) {
    throw InputError(fmt::format("{}: x: expected a state (6,) or states (N, 6), got {} dimensions",
                                 what, x.ndim()));
  }
  const pyb::ssize_t n = x.shape(0);
  Rows force;
  double force_all = 0.0;
  bool scalar = false;
  if (pyb::isinstance<pyb::float_>(force_in) || pyb::isinstance<pyb::int_>(force_in)) {
    force_all = ToFinite(force_in, fmt::format("{}: F", what));
    scalar = true;
  } else {
    try {
      force = Rows::ensure(force_in);
    } catch (const pyb::error_already_set&) {
    }
    if (!force) throw InputError(fmt::format("{}: F: expected a number or {} numbers", what, n));
    if (force.ndim() == 0) {
      force_all = *force.data();
      scalar = true;
    } else if (force.ndim() != 1 || force.shape(0) != n) {
      throw InputError(fmt::format("{}: F: expected {} forces (one per state), got shape {}", what,
                                   n, force.ndim() == 1 ? force.shape(0) : -1));
    }
  }
  const double* xd = x.data();
  const double* fd = scalar ? nullptr : force.data();
  // a NaN never reaches the output: the first input that is not finite, named
  const auto refuse = [&] {
    for (pyb::ssize_t i = 0; i < n * 6; ++i) {
      if (!std::isfinite(xd[i])) {
        throw InputError(
            fmt::format("{}: x[{}, {}] = {}: expected finite numbers", what, i / 6, i % 6, xd[i]));
      }
    }
    if (scalar)
      throw InputError(fmt::format("{}: F = {}: expected a finite force, N", what, force_all));
    for (pyb::ssize_t i = 0; i < n; ++i) {
      if (!std::isfinite(fd[i])) {
        throw InputError(fmt::format("{}: F[{}] = {}: expected finite forces, N", what, i, fd[i]));
      }
    }
  };
  if (many == nullptr) {
    // the per-state path checks first (its functions may throw on a NaN)
    bool finite = scalar ? std::isfinite(force_all) : true;
    for (pyb::ssize_t i = 0; finite && i < n * 6; ++i) finite = std::isfinite(xd[i]);
    for (pyb::ssize_t i = 0; finite && !scalar && i < n; ++i) finite = std::isfinite(fd[i]);
    if (!finite) refuse();
  }
  pyb::array_t<double> out({n, pyb::ssize_t{6}});
  double* od = out.mutable_data();
  bool finite_in = true;
  {
    pyb::gil_scoped_release release;
    if (many != nullptr) {
      // the batch's SIMD lanes on all cores, bit for bit the loop below,
      // the inputs checked as they are read
      finite_in = Derivatives(*many, xd, scalar ? &force_all : fd, scalar ? 0 : 1, od,
                              static_cast<std::size_t>(n), 0);
    } else {
      for (pyb::ssize_t i = 0; i < n; ++i) {
        const State s = Eigen::Map<const State>(xd + 6 * i);
        Eigen::Map<State>(od + 6 * i) = f(s, scalar ? force_all : fd[i]);
      }
    }
  }
  if (!finite_in) refuse();
  return out;
}

// energy-like functions of a state: a number for one state, N for (N, 6)
template <class F>
pyb::object PerStateScalar(const pyb::object& x_in, std::string_view what, F&& f) {
  Rows x;
  try {
    x = Rows::ensure(x_in);
  } catch (const pyb::error_already_set&) {
  }
  if (!x) throw InputError(fmt::format("{}: x: expected numbers", what));
  if (x.ndim() == 1 && x.shape(0) == 6) return pyb::float_(f(ToState(x, what)));
  if (x.ndim() != 2 || x.shape(1) != 6) {
    throw InputError(fmt::format("{}: x: expected a state (6,) or states (N, 6)", what));
  }
  const pyb::ssize_t n = x.shape(0);
  pyb::array_t<double> out(n);
  for (pyb::ssize_t i = 0; i < n; ++i) {
    const State s = Eigen::Map<const State>(x.data() + 6 * i);
    if (!s.allFinite())
      throw InputError(fmt::format("{}: x[{}]: expected finite numbers", what, i));
    out.mutable_data()[i] = f(s);
  }
  return out;
}

Equilibrium ToEquilibrium(const std::string& name) { return ParseEquilibrium(name); }

// the model a Python user holds: the rig's EL model and its BM form
struct Model {
  explicit Model(const Rig& r) : el(r), bm(r) {}
  EulerLagrangeModel el;
  BraytonMoserModel bm;
};

}  // namespace

void BindModel(pyb::module_& m) {
  pyb::class_<Circuit>(m, "Circuit",
                       "An equivalent circuit (docs/circuits.md): mesh inductances L (H), "
                       "elastances 1/C (1/F), resistances R (Ohm), its state space A, B and the "
                       "map to the mechanical state")
      .def_property_readonly("mode", [](const Circuit& c) { return std::string(ToString(c.mode)); })
      .def_property_readonly("equilibrium",
                             [](const Circuit& c) { return std::string(ToString(c.equilibrium)); })
      .def_readonly("inductance", &Circuit::inductance, "L, 3x3, H")
      .def_readonly("elastance", &Circuit::elastance, "s_j / C_j, 1/F (0: no capacitor)")
      .def_readonly("resistance", &Circuit::resistance, "R, 3x3, Ohm")
      .def_readonly("A", &Circuit::A, "6x6, the circuit's state matrix")
      .def_property_readonly(
          "B", [](const Circuit& c) { return ReadOnly(Eigen::MatrixXd(c.B)); }, "6x1")
      .def_readonly("to_mechanical", &Circuit::to_mechanical,
                    "6x6 S: the mechanical state is S times the circuit's")
      .def_readonly("warnings", &Circuit::warnings)
      .def_property_readonly(
          "elements",
          [](const Circuit& c) {
            pyb::dict out;
            for (const CircuitElement& e : c.elements) {
              pyb::dict d;
              d["value"] = e.value ? pyb::object(pyb::float_(*e.value)) : pyb::object(pyb::none());
              d["unit"] = e.unit;
              d["expression"] = e.expression;
              d["meaning"] = e.meaning;
              out[pyb::str(e.name)] = d;
            }
            return out;
          },
          "Table 2's view: each element's value (SI; None for an infinite capacitor), unit, "
          "expression and meaning")
      .def(
          "to_dict", [](const Circuit& c) { return FromJson(docs::CircuitJson(c)); },
          "As `cpdip circuit --json`")
      .def(
          "netlist",
          [](const Circuit& c, const pyb::object& x0, double t_stop, double t_step, double source_e,
             const std::string& output_file) {
            SpiceTransient tran;
            tran.t_stop_s = t_stop;
            tran.t_step_s = t_step;
            tran.source_e = source_e;
            tran.output_file = output_file;
            if (!(t_stop > 0.0) || !std::isfinite(t_stop)) {
              throw InputError(fmt::format("t_stop = {}: expected a finite time > 0 s", t_stop));
            }
            if (!(t_step > 0.0) || !(t_step <= t_stop)) {
              throw InputError(fmt::format("t_step = {}: expected 0 < t_step <= t_stop s", t_step));
            }
            if (!std::isfinite(source_e)) {
              throw InputError(fmt::format("source_e = {}: expected a finite voltage", source_e));
            }
            return SpiceNetlist(c, ToState(x0, "x0"), tran);
          },
          pyb::arg("x0") = std::vector<double>{0.0, 0.05, -0.05, 0.0, 0.0, 0.0},
          pyb::arg("t_stop") = 0.5, pyb::arg("t_step") = 1e-3, pyb::arg("source_e") = 0.0,
          pyb::arg("output_file") = "cpdip_tran.txt",
          "The ngspice netlist of a transient from the mechanical state x0 (deviation from the "
          "equilibrium; default [0, 0.05, -0.05, 0, 0, 0] as the program's), t_stop and t_step in "
          "s, the source E in V (= N); what "
          "`cpdip circuit --netlist` writes")
      .def("__repr__", [](const Circuit& c) {
        return fmt::format("cpdip.Circuit(mode={:?}, equilibrium={:?})", ToString(c.mode),
                           ToString(c.equilibrium));
      });

  pyb::class_<Model>(
      m, "Model",
      "The cart-pole double inverted pendulum's dynamics on a rig: the Euler-Lagrange model "
      "(eqs 1-8 with the friction of docs/paper.md) and its Brayton-Moser form. State "
      "[x, th1, th2, xd, th1d, th2d] in m, rad, m/s, rad/s; F the force on the cart, N.")
      .def(pyb::init([](const pyb::object& rig) { return Model(ToRig(rig)); }),
           pyb::arg("rig") = pyb::none(),
           "rig: a cpdip.Rig, a rig file's path, or None for the built-in rig")
      .def_property_readonly(
          "rig",
          [](const Model& md) {
            return Frozen(md.el.rig(),
                          "a model is built once from its rig: r = model.rig.copy(), change r, "
                          "then cpdip.Model(r)");
          },
          "The model's rig, read-only (a model is built once from it; copy() to change it)")
      .def(
          "derivative",
          [](const Model& md, const pyb::object& x, const pyb::object& force) {
            return PerState(
                x, force, "derivative",
                [&](const State& s, double f) { return md.el.Derivative(s, f); }, &md.el);
          },
          pyb::arg("x"), pyb::arg("F") = 0.0,
          "dx/dt = f(x, F): on one state (6,) with a force (N), or on states (N, 6) with a "
          "force each (N,) or one for all; the GIL is released over many")
      .def(
          "bm_derivative",
          [](const Model& md, const pyb::object& x, const pyb::object& force) {
            return PerState(x, force, "bm_derivative", [&](const State& s, double f) {
              return md.bm.MechanicalDerivative(s, f);
            });
          },
          pyb::arg("x"), pyb::arg("F") = 0.0,
          "dx/dt through the Brayton-Moser equations -Q(z) dz/dt = grad P(z) (eq 16), with the "
          "cart's virtual capacitor C1 (the cart also feels -x/C1); InputError outside the "
          "BM coordinates' domain (|th1| < 90 deg, |th1 + th2| < 90 deg)")
      .def(
          "step",
          [](const Model& md, const pyb::object& x, const pyb::object& force, double h) {
            if (!(h > 0.0) || !std::isfinite(h)) {
              throw InputError(fmt::format("step: h = {}: expected a finite step > 0 s", h));
            }
            return PerState(x, force, "step", [&](const State& s, double f) {
              return md.el.Rk4StepConstantForce(s, f, h);
            });
          },
          pyb::arg("x"), pyb::arg("F"), pyb::arg("h"),
          "One RK4 step of h seconds under a constant force (the simulator's integrator)")
      .def(
          "mass_matrix",
          [](const Model& md, const pyb::object& q) {
            const Eigen::MatrixXd v = ToMatrix(q, "q", 3, 1);
            return Eigen::MatrixXd(md.el.MassMatrix(v.col(0)));
          },
          pyb::arg("q"), "M(q), 3x3, at q = [x, th1, th2]")
      .def_property_readonly(
          "damping_matrix",
          [](const Model& md) { return ReadOnly(Eigen::MatrixXd(md.el.DampingMatrix())); },
          "D, 3x3: the friction's generalised forces are -D qd (docs/paper.md erratum 2)")
      .def(
          "linearize",
          [](const Model& md, const std::string& eq) {
            const Linearization lin = md.el.Linearize(ToEquilibrium(eq));
            return pyb::make_tuple(Eigen::MatrixXd(lin.A), Eigen::MatrixXd(lin.B));
          },
          pyb::arg("equilibrium") = "upright",
          "(A, B), 6x6 and 6x1, of d/dt dx = A dx + B dF about an equilibrium: 'upright', "
          "'down', 'up-down' (link 1 up, link 2 hanging) or 'down-up' (as `cpdip linearize`)")
      .def(
          "eigenvalues",
          [](const Model& md, const std::string& eq) {
            const auto e = SortedEigenvalues(md.el.Linearize(ToEquilibrium(eq)).A);
            return Eigen::VectorXcd(Eigen::Map<const Eigen::VectorXcd>(e.data(), e.size()));
          },
          pyb::arg("equilibrium") = "upright",
          "The open loop's eigenvalues about an equilibrium, 1/s, largest real part first")
      .def_static(
          "equilibrium_state",
          [](const std::string& eq) {
            return Eigen::VectorXd(EquilibriumState(ToEquilibrium(eq)));
          },
          pyb::arg("equilibrium") = "upright", "The equilibrium's state")
      .def(
          "kinetic_energy",
          [](const Model& md, const pyb::object& x) {
            return PerStateScalar(x, "kinetic_energy",
                                  [&](const State& s) { return md.el.KineticEnergy(s); });
          },
          pyb::arg("x"), "T, J, of a state (6,) or states (N, 6)")
      .def(
          "potential_energy",
          [](const Model& md, const pyb::object& x) {
            return PerStateScalar(x, "potential_energy", [&](const State& s) {
              return md.el.PotentialEnergy(s.head<3>());
            });
          },
          pyb::arg("x"), "V, J (zero with both links horizontal)")
      .def(
          "energy",
          [](const Model& md, const pyb::object& x) {
            return PerStateScalar(x, "energy",
                                  [&](const State& s) { return md.el.TotalEnergy(s); });
          },
          pyb::arg("x"), "T + V, J")
      .def(
          "dissipated_power",
          [](const Model& md, const pyb::object& x) {
            return PerStateScalar(x, "dissipated_power",
                                  [&](const State& s) { return md.el.DissipatedPower(s); });
          },
          pyb::arg("x"), "The friction's power, W (>= 0): -dE/dt at F = 0")
      .def(
          "to_bm",
          [](const Model& md, const pyb::object& x) {
            const BmState z = md.bm.FromMechanical(ToState(x, "x"));
            return pyb::make_tuple(Eigen::VectorXd(z.i), Eigen::VectorXd(z.v));
          },
          pyb::arg("x"),
          "(i, v): the inductor currents [xd, th1d, th2d] and the capacitor voltages "
          "[x/C1, -K1 sin th1, -K2 sin(th1 + th2)] of a state")
      .def(
          "from_bm",
          [](const Model& md, const pyb::object& i, const pyb::object& v) {
            BmState z;
            z.i = ToMatrix(i, "i", 3, 1).col(0);
            z.v = ToMatrix(v, "v", 3, 1).col(0);
            return Eigen::VectorXd(md.bm.ToMechanical(z));
          },
          pyb::arg("i"), pyb::arg("v"), "The mechanical state of (i, v)")
      .def(
          "mixed_potential",
          [](const Model& md, const pyb::object& x, double e) {
            return md.bm.MixedPotential(md.bm.FromMechanical(ToState(x, "x")), e);
          },
          pyb::arg("x"), pyb::arg("E") = 0.0, "P(i, v) of eq 15 at a state, with the source E, W")
      .def(
          "circuit",
          [](const Model& md, const std::string& mode, const std::string& eq) {
            return docs::BuildCircuit(md.el.rig(), ParseCircuitMode(mode), ToEquilibrium(eq));
          },
          pyb::arg("mode") = "exact", pyb::arg("equilibrium") = "upright",
          "The equivalent circuit: 'exact' (from the mechanics at an equilibrium) or 'paper' "
          "(Table 2 and eqs 22-23, upright), as `cpdip circuit`")
      .def("__repr__",
           [](const Model& md) { return fmt::format("cpdip.Model(rig={:?})", md.el.rig().name); });
}

}  // namespace cpdip::py
