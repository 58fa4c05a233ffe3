#pragma once
/// @file
/// The controller as portable C99 (`cpdip codegen controller`, docs/codegen.md):
/// one header and one source that any target's toolchain compiles, doing
/// what Controller::Step and Supervisor::Update do in one period, on the
/// encoders' counts:
///
///   y   = (counts + zero_counts) * resolution        counts to m, rad
///   xh  = [y, H(y)]                                  eq 32's filters (Tustin, DF-II transposed)
///   v   = -K (xh - x_ref) + d_k                      d: Fig 8's impulses, by period count (as the
///   C++) u   = clamp(clamp(v, u_prev -+ slew Ts), -+Umax)  the limits out = u while the supervisor
///   runs, else 0 V      its limits, latched trip
///
/// and, with a swing-up's schedule, its plan and gains as constant tables
/// (u_k = u[k] - K[k] (xh_k - x[k]) for the schedule's periods, then the law
/// above). In double the generated step gives the C++ Controller's commands
/// bit for bit: every expression is the C++'s, in its order and with its
/// parentheses, the constants are hexadecimal literals of the C++'s own
/// doubles (the filters' coefficients as DerivativeFilter computes them, the
/// slew step as Limit computes it), and contraction into fused multiply-adds
/// is off (`#pragma STDC FP_CONTRACT OFF`, and `-std=c99`'s default in GCC).
/// In float the same code runs in single precision (docs/codegen.md gives
/// the bound and its argument).
///
/// No allocation, no global state (the caller owns the state struct), no libm
/// (fabs, fmod, isfinite are written out), <stdint.h> alone.

#include <string>
#include <vector>

#include "cpdip/control/controller.hpp"
#include "cpdip/loop/supervisor.hpp"

namespace cpdip::codegen {

enum class Precision { kDouble, kFloat };

/// What the code is generated from, and what its comments say of it.
struct ControllerSpec {
  ControllerParams controller;  ///< validated here (InputError); not full_state
  SupervisorLimits limits;      ///< +inf: that check is left out of the code
  std::string name;             ///< the scenario's name, for the comments
  std::string rig_source;       ///< where the rig came from ("rigs/paper.toml", "the built-in rig")
  std::string gain_source;      ///< where K came from (the design, the scenario's gain)
  std::vector<std::string> assumptions;  ///< the scenario's, quoted in the header
  std::string command;                   ///< the generating command line
  std::string program;                   ///< "cpdip 0.1.0 (revision ...)"
};

struct GeneratedController {
  std::string header_name, source_name;  ///< "PREFIX.h", "PREFIX.c"
  std::string header, source;
};

/// InputError unless `prefix` is a C identifier of at most 20 characters
/// (letters, digits, '_', not starting with a digit) that no C keyword or
/// reserved name (a leading underscore) is.
void ValidatePrefix(const std::string& prefix);

/// The controller of `spec` as C99; InputError naming what cannot be
/// generated (an ideal full-state controller has no encoders).
GeneratedController GenerateController(const ControllerSpec& spec, Precision precision,
                                       const std::string& prefix);

}  // namespace cpdip::codegen
