#pragma once
// Internal to swingup/: IPOPT's statuses (Ipopt::ApplicationReturnStatus, as
// an int: no IPOPT header here), by the names its documentation gives them.

#include <string>

namespace cpdip::swingup::detail {

/// "Solve_Succeeded", "Infeasible_Problem_Detected", ...; "unknown" else.
std::string StatusName(int status);
/// Solve_Succeeded or Solved_To_Acceptable_Level.
bool Converged(int status);

}  // namespace cpdip::swingup::detail
