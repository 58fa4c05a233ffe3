#pragma once
/// @file
/// How far the float code's commands may be from the C++ double
/// controller's (docs/codegen.md, "Within a bound in float"): a bound on each
/// period's command derived from the double run alone, never from the float
/// results, by the standard model of floating-point arithmetic.

#include <span>
#include <vector>

#include "cpdip/control/controller.hpp"

namespace cpdip::codegen {

/// The bound on |u_float - u_double| of each period of a run of the C++
/// controller `params` whose outputs (Controller::Step, in order from its
/// reset) were `run`, V. For eq 32's filters (the Kalman filter has no
/// a-priori bound: docs/codegen.md); the comparison holds up to the first trip
/// of either (a float estimate at a limit may cross it a period before or
/// after the double).
std::vector<double> FloatBounds(const ControllerParams& params,
                                std::span<const ControllerOutput> run);

}  // namespace cpdip::codegen
