// cpdip dynamics | linearize | params

#include <fmt/format.h>

#include <iostream>

#include "cli_util.hpp"
#include "commands.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/io/rig_file.hpp"
#include "cpdip/model/brayton_moser.hpp"
#include "cpdip/model/euler_lagrange.hpp"

namespace cpdip::cli {
namespace {

constexpr const char* kStateNames[6] = {"x", "th1", "th2", "xd", "th1d", "th2d"};
constexpr const char* kRateUnits[6] = {"m/s", "rad/s", "rad/s", "m/s^2", "rad/s^2", "rad/s^2"};

struct DynamicsOptions {
  std::string params;
  std::string state;
  double force_n = 0.0;
  std::string form = "el";
  bool json = false;
};

void RunDynamics(const DynamicsOptions& o) {
  const std::vector<double> s = ParseNumberList("--state", o.state, 6);
  if (!std::isfinite(o.force_n)) {
    throw InputError(fmt::format("--force = {}: expected a finite force in N", o.force_n));
  }
  if (o.form != "el" && o.form != "bm") {
    throw InputError(fmt::format(
        "--form {}: expected \"el\" (Euler-Lagrange) or \"bm\" (Brayton-Moser)", o.form));
  }
  const Rig rig = LoadRigOption(o.params);
  const EulerLagrangeModel model(rig);
  const State x = Eigen::Map<const State>(s.data());
  State xdot;
  if (o.form == "bm") {
    try {
      xdot = BraytonMoserModel(rig).MechanicalDerivative(x, o.force_n);
    } catch (const BmDomainError& e) {
      throw InputError(fmt::format("--state with --form bm: {}", e.what()));
    }
  } else {
    xdot = model.Derivative(x, o.force_n);
  }
  if (!xdot.allFinite()) {
    throw NumericalError("the state derivative is not finite at this state");
  }
  if (o.json) {
    EmitJson({{"xdot", VectorJson(xdot)},
              {"state", VectorJson(x)},
              {"force", o.force_n},
              {"form", o.form},
              {"energy", model.TotalEnergy(x)}});
    return;
  }
  std::cout << fmt::format("state derivative f(x, F), {} form, F = {} N\n",
                           o.form == "bm" ? "Brayton-Moser" : "Euler-Lagrange", o.force_n);
  if (o.form == "bm") {
    std::cout << fmt::format(
        "  (through the BM equations with the virtual capacitor C1 = {} F: the cart also feels "
        "-x/C1)\n",
        rig.circuit.virtual_capacitance_f);
  }
  for (int i = 0; i < 6; ++i) {
    std::cout << fmt::format("  d{:<5}/dt = {:>16.9g} {}\n", kStateNames[i], xdot[i],
                             kRateUnits[i]);
  }
  std::cout << fmt::format("  energy E = T + V = {:.9g} J\n", model.TotalEnergy(x));
}

struct LinearizeOptions {
  std::string params;
  std::string equilibrium = "upright";
  bool json = false;
};

void RunLinearize(const LinearizeOptions& o) {
  const Equilibrium eq = ParseEquilibrium(o.equilibrium);
  const EulerLagrangeModel model(LoadRigOption(o.params));
  const Linearization lin = model.Linearize(eq);
  const auto eig = SortedEigenvalues(lin.A);
  if (o.json) {
    EmitJson({{"equilibrium", ToString(eq)},
              {"x_eq", VectorJson(lin.x_eq)},
              {"A", ToJson(lin.A)},
              {"B", VectorJson(lin.B)},
              {"eigenvalues", EigenvaluesJson(eig)}});
    return;
  }
  std::cout << fmt::format(
      "linearisation about the {} equilibrium x_eq = [{}], d/dt dx = A dx + B dF\n", ToString(eq),
      fmt::join(lin.x_eq, ", "));
  std::cout << "state order [x, th1, th2, xd, th1d, th2d]; F in N\nA =\n"
            << MatrixText(lin.A) << "B =\n"
            << MatrixText(lin.B.transpose()) << "eigenvalues (1/s):\n";
  for (const auto& z : eig) std::cout << "  " << ComplexText(z) << '\n';
}

struct ParamsOptions {
  std::string params;
  std::string check;
  bool json = false;
  bool plain = false;
};

nlohmann::json RigJson(const Rig& rig) {
  nlohmann::json doc = nlohmann::json::object();
  for (const SectionSpec& section : RigSchema()) {
    nlohmann::json& table = section.name.empty() ? doc : doc[std::string(section.name)];
    for (const FieldSpec& field : section.fields) {
      std::visit([&](const auto& v) { table[std::string(field.key)] = v; }, field.get(rig));
    }
  }
  return doc;
}

void RunParams(const ParamsOptions& o) {
  if (!o.check.empty()) {
    const Rig rig = LoadRigFile(o.check);
    if (o.json) {
      EmitJson({{"ok", true}, {"file", o.check}, {"rig", RigJson(rig)}});
    } else {
      std::cout << fmt::format("{}: ok (rig \"{}\")\n", o.check, rig.name);
    }
    return;
  }
  const Rig rig = LoadRigOption(o.params);
  if (o.json) {
    EmitJson(RigJson(rig));
  } else {
    std::cout << FormatRig(rig, !o.plain);
  }
}

}  // namespace

void AddModelCommands(CLI::App& app) {
  static DynamicsOptions dyn;
  CLI::App* d = app.add_subcommand("dynamics", "Evaluate the state derivative f(x, F)");
  d->add_option("--state", dyn.state,
                "x,th1,th2,xd,th1d,th2d (m, rad, m/s, rad/s); write --state=-0.6,...")
      ->required();
  d->add_option("--force", dyn.force_n, "horizontal force on the cart, N (default 0)");
  d->add_option("--form", dyn.form,
                "el: Euler-Lagrange (default); bm: through the Brayton-Moser equations (needs "
                "|th1| < pi/2, |th1 + th2| < pi/2)");
  d->add_option("--params", dyn.params, "rig file (TOML); the built-in rig when absent");
  d->add_flag("--json", dyn.json, "machine-readable JSON on stdout");
  d->callback([] { RunDynamics(dyn); });

  static LinearizeOptions lin;
  CLI::App* l = app.add_subcommand("linearize", "Analytic linearisation A, B about an equilibrium");
  l->add_option("--equilibrium", lin.equilibrium,
                "upright (default), down, up-down (bottom up, top hanging), down-up");
  l->add_option("--params", lin.params, "rig file (TOML); the built-in rig when absent");
  l->add_flag("--json", lin.json, "machine-readable JSON on stdout");
  l->callback([] { RunLinearize(lin); });

  static ParamsOptions par;
  CLI::App* p = app.add_subcommand(
      "params", "Print a rig as a commented TOML file (the built-in rig by default), or check one");
  p->add_option("--check", par.check, "validate this rig file and report every problem");
  p->add_option("--params", par.params, "rig file to print instead of the built-in rig");
  p->add_flag("--json", par.json, "the rig as JSON");
  p->add_flag("--plain", par.plain, "TOML without the documenting comments");
  p->callback([] { RunParams(par); });
}

}  // namespace cpdip::cli
