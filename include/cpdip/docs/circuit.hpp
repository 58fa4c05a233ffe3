#pragma once
// The circuit as a Table-2 style text table and as JSON, shared by
// `cpdip circuit` and the circuit stage of `cpdip reproduce`.

#include <nlohmann/json.hpp>

#include <string>

#include "cpdip/model/circuit.hpp"

namespace cpdip::docs {

/// PaperCircuit(rig) or ExactCircuit(model of rig, eq).
Circuit BuildCircuit(const Rig& rig, CircuitMode mode, Equilibrium eq);

/// {"mode", "equilibrium", "elements": {name: value or null}, "expressions",
///  "A", "B", "eigenvalues", "to_mechanical", "warnings"}
nlohmann::json CircuitJson(const Circuit& c);

/// Element | symbolic expression | value and unit | meaning, then A, B, the
/// eigenvalues and the warnings.
std::string CircuitText(const Circuit& c);

/// "6.63882 F", "inf", ...
std::string ElementValueText(const CircuitElement& e);

}  // namespace cpdip::docs
