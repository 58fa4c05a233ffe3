// cpdip reproduce: the paper's pipeline end to end, one stage after another.
//
// Stages so far: 1 the rig and its assumptions, 2 the linearisation and the
// open-loop poles, 3 the equivalent circuits (Table 2 beside the paper's
// printed values and the exact circuit). Each later part appends its stage.

#include <fmt/format.h>

#include <iostream>

#include "circuit_report.hpp"
#include "cli_util.hpp"
#include "commands.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/model/circuit.hpp"
#include "cpdip/model/euler_lagrange.hpp"

namespace cpdip::cli {
namespace {

struct ReproduceOptions {
  std::string params;
  bool json = false;
};

// stage 1: the rig, every number with its symbol and unit, then the assumptions
nlohmann::json StageRig(const Rig& rig, std::ostream& out) {
  nlohmann::json j;
  out << fmt::format("== Stage 1: the rig ==\n{}\n", rig.name);
  out << fmt::format("  {:<16} {:<6} {:>12}  {}\n", "key", "symbol", "value", "unit");
  for (const SectionSpec& section : RigSchema()) {
    for (const FieldSpec& field : section.fields) {
      if (field.kind != FieldKind::kNumber) continue;
      const double v = std::get<double>(field.get(rig));
      const std::string key = QualifiedKey(section, field);
      out << fmt::format("  {:<16} {:<6} {:>12.6g}  {}\n", key, field.symbol, v, field.unit);
      j["values"][key] = v;
    }
  }
  out << fmt::format("  friction model: {}\n", ToString(rig.friction_model));
  j["friction_model"] = ToString(rig.friction_model);
  out << "assumptions:\n";
  if (rig.assumptions.empty()) out << "  (none stated in the rig file)\n";
  for (const std::string& a : rig.assumptions) out << "  - " << a << '\n';
  j["name"] = rig.name;
  j["assumptions"] = rig.assumptions;
  return j;
}

// stage 2: A, B at the upright equilibrium and the open-loop poles at all four
nlohmann::json StageLinearization(const EulerLagrangeModel& model, std::ostream& out) {
  nlohmann::json j;
  const Linearization up = model.Linearize(Equilibrium::kUpright);
  out << "\n== Stage 2: linearisation (Euler-Lagrange, analytic) ==\n";
  out << "about the upright equilibrium, state [x, th1, th2, xd, th1d, th2d], input F (N)\nA =\n"
      << MatrixText(up.A) << "B =\n"
      << MatrixText(up.B.transpose());
  j["A"] = ToJson(up.A);
  j["B"] = VectorJson(up.B);
  out << "open-loop poles (1/s; the paper prints none to compare with):\n";
  for (Equilibrium eq : kAllEquilibria) {
    const auto eig = SortedEigenvalues(model.Linearize(eq).A);
    int unstable = 0;
    for (const auto& z : eig) unstable += z.real() > 1e-9 ? 1 : 0;
    std::string text;
    for (const auto& z : eig) text += (text.empty() ? "" : ", ") + ComplexText(z);
    out << fmt::format("  {:<8} {} unstable: {}\n", ToString(eq), unstable, text);
    j["poles"][std::string(ToString(eq))] = EigenvaluesJson(eig);
  }
  return j;
}

// stage 3: Table 2 computed from the rig, as printed, and the exact circuit
nlohmann::json StageCircuit(const Rig& rig, const EulerLagrangeModel& model, std::ostream& out) {
  struct Printed {
    const char* name;
    const char* value;
  };
  // Table 2 of the paper, as printed
  constexpr Printed kTable2[] = {
      {"L1", "1.095 H"},      {"L2", "0.0025 H"}, {"L3", "0.0027 H"},  {"C1", "1e9 F"},
      {"C2", "6.6388 F"},     {"C3", "5.6651 F"}, {"R1", "0.001 Ohm"}, {"R2", "0.000565 Ohm"},
      {"R3", "0.000072 Ohm"}, {"m12", "0.0514"},  {"m13", "0"},        {"m23", "0.0026"}};
  const Circuit paper = PaperCircuit(rig);
  const Circuit exact = ExactCircuit(model, Equilibrium::kUpright);
  out << "\n== Stage 3: the equivalent circuit (Table 2; eqs 22-23) ==\n";
  out << fmt::format("  {:<4} {:<16} {:>14} {:>14}   {:<28} {:>14}\n", "elem", "paper formula",
                     "from the rig", "printed", "exact circuit (upright)", "value");
  nlohmann::json rows = nlohmann::json::array();
  for (const Printed& p : kTable2) {
    const CircuitElement& pe = paper.element(p.name);
    const CircuitElement& ee = exact.element(p.name);
    out << fmt::format("  {:<4} {:<16} {:>14} {:>14}   {:<28} {:>14}\n", p.name, pe.expression,
                       ElementValueText(pe), p.value, ee.expression, ElementValueText(ee));
    rows.push_back({{"element", p.name},
                    {"paper", pe.value ? nlohmann::json(*pe.value) : nlohmann::json(nullptr)},
                    {"printed", p.value},
                    {"exact", ee.value ? nlohmann::json(*ee.value) : nlohmann::json(nullptr)}});
  }
  const CircuitElement& r4 = exact.element("R4");
  out << fmt::format("  {:<4} {:<16} {:>14} {:>14}   {:<28} {:>14}\n", "R4", "-", "-", "-",
                     r4.expression, ElementValueText(r4));
  out << "  (the exact circuit's charges are [x, th1, th1 + th2]; its R3 = b2 is shared by meshes "
         "2 "
         "and 3)\n";
  const auto poles = [](const Circuit& c) {
    std::string text;
    for (const auto& z : SortedEigenvalues(c.A))
      text += (text.empty() ? "" : ", ") + ComplexText(z);
    return text;
  };
  out << "open-loop poles, paper's circuit (eqs 22-23 as printed): " << poles(paper) << '\n';
  out << "open-loop poles, exact circuit (= the mechanical linearisation): " << poles(exact)
      << '\n';
  for (const std::string& w : paper.warnings) out << "  paper's circuit: " << w << '\n';
  for (const std::string& w : exact.warnings) out << "  exact circuit: " << w << '\n';
  return {{"table2", rows}, {"paper", CircuitJson(paper)}, {"exact", CircuitJson(exact)}};
}

void RunReproduce(const ReproduceOptions& o) {
  const Rig rig = LoadRigOption(o.params);
  const EulerLagrangeModel model(rig);
  std::ostringstream text;
  nlohmann::json doc;
  doc["paper"] =
      "Yaren & Kizir, Power-based modelling and control: experimental results on a cart-pole "
      "double inverted pendulum";
  doc["stages"]["rig"] = StageRig(rig, text);
  doc["stages"]["linearization"] = StageLinearization(model, text);
  doc["stages"]["circuit"] = StageCircuit(rig, model, text);
  if (o.json) {
    EmitJson(doc);
  } else {
    std::cout << "cpdip reproduce: " << doc["paper"].get<std::string>() << "\n\n" << text.str();
  }
}

}  // namespace

void AddReproduceCommand(CLI::App& app) {
  static ReproduceOptions rep;
  CLI::App* r = app.add_subcommand("reproduce", "Run the paper's pipeline end to end and report");
  r->add_option("--params", rep.params, "rig file (TOML); the built-in rig when absent");
  r->add_flag("--json", rep.json, "the report as JSON");
  r->callback([] { RunReproduce(rep); });
}

}  // namespace cpdip::cli
