#include "cpdip/docs/circuit.hpp"

#include <fmt/format.h>

#include "cpdip/docs/format.hpp"
#include "cpdip/numerics/spectral.hpp"

namespace cpdip::docs {

Circuit BuildCircuit(const Rig& rig, CircuitMode mode, Equilibrium eq) {
  if (mode == CircuitMode::kPaper) return PaperCircuit(rig);
  return ExactCircuit(EulerLagrangeModel(rig), eq);
}

nlohmann::json CircuitJson(const Circuit& c) {
  nlohmann::json elements = nlohmann::json::object(), expressions = nlohmann::json::object();
  for (const CircuitElement& e : c.elements) {
    elements[e.name] = e.value ? nlohmann::json(*e.value) : nlohmann::json(nullptr);
    expressions[e.name] = e.expression;
  }
  return {{"mode", ToString(c.mode)},
          {"equilibrium", ToString(c.equilibrium)},
          {"elements", elements},
          {"expressions", expressions},
          {"A", ToJson(c.A)},
          {"B", VectorJson(c.B)},
          {"eigenvalues", EigenvaluesJson(SortedEigenvalues(c.A))},
          {"to_mechanical", ToJson(c.to_mechanical)},
          {"warnings", c.warnings}};
}

std::string ElementValueText(const CircuitElement& e) {
  return e.value ? fmt::format("{:.6g} {}", *e.value, e.unit) : std::string("inf");
}

std::string CircuitText(const Circuit& c) {
  std::string out = fmt::format(
      "{} equivalent circuit about the {} equilibrium; state [q1, q2, q3, i1, i2, i3]{}\n",
      c.mode == CircuitMode::kPaper ? "The paper's" : "The exact", ToString(c.equilibrium),
      c.mode == CircuitMode::kPaper ? " = [x, th1, th2, xd, th1d, th2d] (Table 3)"
                                    : " = [x, th1, th1+th2, xd, th1d, th1d+th2d]");
  out +=
      fmt::format("  {:<5} {:<48} {:>14}  {}\n", "elem", "symbolic expression", "value", "meaning");
  for (const CircuitElement& e : c.elements) {
    out += fmt::format("  {:<5} {:<48} {:>14}  {}\n", e.name, e.expression, ElementValueText(e),
                       e.meaning);
  }
  out += "A =\n" + MatrixText(c.A) + "B =\n" + MatrixText(c.B.transpose()) + "eigenvalues (1/s):";
  for (const auto& z : SortedEigenvalues(c.A)) out += "  " + ComplexText(z);
  out += '\n';
  for (const std::string& w : c.warnings) out += "warning: " + w + '\n';
  return out;
}

}  // namespace cpdip::docs
