// cpdip reproduce: the paper's pipeline end to end, one stage after another.
//
// Stages so far: 1 the rig and its assumptions, 2 the linearisation and the
// open-loop poles. Each later part of the toolkit appends its stage here.

#include <fmt/format.h>

#include <iostream>

#include "cli_util.hpp"
#include "commands.hpp"
#include "cpdip/core/error.hpp"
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
