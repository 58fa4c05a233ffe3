// cpdip circuit: the paper's equivalent circuit (Table 2, eqs 22-23) or the
// exact one, as a table, as JSON, or as an ngspice netlist.

#include <fmt/format.h>

#include <Eigen/LU>
#include <fstream>
#include <iostream>

#include "cli_util.hpp"
#include "commands.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/docs/circuit.hpp"
#include "cpdip/model/circuit.hpp"

namespace cpdip::cli {
namespace {

struct CircuitOptions {
  std::string params;
  std::string mode = "paper";
  std::string equilibrium = "upright";
  std::string spice;
  std::string spice_output;
  std::string x0 = "0,0.05,-0.05,0,0,0";
  double t_stop_s = 0.5;
  double t_step_s = 1e-3;
  double source_e = 0.0;
  bool json = false;
};

void RunCircuit(const CircuitOptions& o, const CLI::App& app) {
  const CircuitMode mode = ParseCircuitMode(o.mode);
  const Equilibrium eq = ParseEquilibrium(o.equilibrium);
  if (mode == CircuitMode::kPaper && eq != Equilibrium::kUpright) {
    throw InputError(fmt::format(
        "--equilibrium {} with --mode paper: the paper's circuit (Table 2) describes the upright "
        "equilibrium only; use --mode exact",
        o.equilibrium));
  }
  const Rig rig = LoadRigOption(o.params);
  const Circuit c = BuildCircuit(rig, mode, eq);
  if (!o.spice.empty()) {
    // the initial state is given in mechanical coordinates, as a deviation from x_eq
    const std::vector<double> x0 = ParseNumberList("--x0", o.x0, 6);
    const Vector6 x0_mech = Eigen::Map<const Vector6>(x0.data());
    const Vector6 x0_circuit = c.to_mechanical.inverse() * x0_mech;
    SpiceTransient tran;
    tran.t_stop_s = o.t_stop_s;
    tran.t_step_s = o.t_step_s;
    tran.source_e = o.source_e;
    tran.output_file = o.spice_output.empty() ? o.spice + ".tran.txt" : o.spice_output;
    const std::string netlist = SpiceNetlist(c, x0_circuit, tran);
    std::ofstream out(o.spice);
    out << netlist;
    out.close();
    if (!out) throw InputError(fmt::format("--spice {}: cannot write the netlist", o.spice));
    std::cerr << fmt::format("wrote {} (run: ngspice -b {}; it writes {})\n", o.spice, o.spice,
                             tran.output_file);
  } else if (app.count("--x0") || app.count("--t-stop") || app.count("--t-step") ||
             app.count("--source") || app.count("--spice-output")) {
    throw InputError(
        "--x0, --t-stop, --t-step, --source and --spice-output set the netlist's "
        "transient: give --spice FILE too");
  }
  if (o.json) {
    EmitJson(CircuitJson(c));
  } else {
    std::cout << CircuitText(c);
  }
}

}  // namespace

void AddCircuitCommand(CLI::App& app) {
  static CircuitOptions opt;
  CLI::App* c = app.add_subcommand(
      "circuit",
      "The electrical equivalent circuit: the paper's (Table 2, eqs 22-23) or the exact one");
  c->add_option("--mode", opt.mode, "paper (default: Table 2 and eqs 22-23 as printed) or exact");
  c->add_option("--equilibrium", opt.equilibrium,
                "exact mode: upright (default), down, up-down, down-up");
  c->add_option("--spice", opt.spice, "write an ngspice netlist with a transient analysis here");
  c->add_option("--spice-output", opt.spice_output,
                "file the netlist's wrdata writes (default: FILE.tran.txt)");
  c->add_option("--x0", opt.x0,
                "netlist initial state x - x_eq, mechanical order x,th1,th2,xd,th1d,th2d "
                "(default 0,0.05,-0.05,0,0,0)");
  c->add_option("--t-stop", opt.t_stop_s, "netlist transient length, s (default 0.5)");
  c->add_option("--t-step", opt.t_step_s, "netlist output step, s (default 0.001)");
  c->add_option("--source", opt.source_e, "netlist source E = F from t = 0, V = N (default 0)");
  c->add_option("--params", opt.params, "rig file (TOML); the built-in rig when absent");
  c->add_flag("--json", opt.json, "machine-readable JSON on stdout");
  c->callback([c] { RunCircuit(opt, *c); });
}

}  // namespace cpdip::cli
