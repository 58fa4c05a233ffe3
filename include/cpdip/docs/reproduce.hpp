#pragma once
// The paper's pipeline, stage by stage: what `cpdip reproduce` prints and
// what `cpdip report` draws
// (and the Python module's cpdip.reproduce).

#include <nlohmann/json.hpp>

#include <ostream>

#include "cpdip/model/rig.hpp"

namespace cpdip::docs {

inline constexpr const char* kPaperTitle =
    "Yaren & Kizir, Power-based modelling and control: experimental results on a cart-pole "
    "double inverted pendulum";

/// Runs the six stages on `rig`, writes their text to `text` and returns
/// {"paper", "stages": {"rig", "linearization", "circuit", "controller",
/// "simulation", "identification"}} (the JSON of `cpdip reproduce --json`).
nlohmann::json ReproduceDocument(const Rig& rig, std::ostream& text);

}  // namespace cpdip::docs
