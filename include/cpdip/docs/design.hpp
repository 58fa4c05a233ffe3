#pragma once
// LQR designs and their analysis (cpdip/control/design.hpp) as JSON and text,
// shared by `cpdip lqr` and the controller stage of `cpdip reproduce`.

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "cpdip/control/design.hpp"

namespace cpdip::docs {

/// Poles as [{"re", "im", "damping", "wn"}] (s or z, as the analysis gave them).
nlohmann::json PolesJson(const std::vector<Pole>& poles);
/// Margins as `cpdip lqr --json`'s "margins" (unbounded ones null).
nlohmann::json MarginsJson(const Margins& margins);

/// The JSON of `cpdip lqr --json`: model, discrete, ts, Q, R, designed,
/// care_residual, K, K_mechanical, P, closed_loop_eigenvalues, margins,
/// controllability, cost_to_go; absent or unbounded values are null.
nlohmann::json DesignJson(const DesignReport& report);

/// A readable report of the design.
std::string DesignText(const DesignReport& report);

}  // namespace cpdip::docs
