#pragma once
// Internal to swingup/: one IPOPT solve of the collocation problem
// (swingup/problem.hpp), behind a header that holds no IPOPT type, so that
// only its adapter (ipopt_adapter.cpp) and its status names
// (ipopt_status.cpp) compile against IPOPT's headers.

#include <string>

#include "cpdip/swingup/collocation.hpp"
#include "cpdip/swingup/dynamics.hpp"
#include "cpdip/swingup/plan.hpp"

namespace cpdip::swingup::detail {

/// What a solve gave: IPOPT's status, by its name, and the collocation at
/// the last iterate.
struct Solve {
  bool converged = false;                 ///< Solve_Succeeded or Solved_To_Acceptable_Level
  std::string status = "Internal_Error";  ///< IPOPT's ApplicationReturnStatus, by name
  Collocation collocation;
  int iterations = 0;
};

/// The transcription of `r` at `duration_s` (the first guess, when `free_time`,
/// of a free T), warm-started from `warm` when given; one solve at a time in
/// the process (Debian's sequential MUMPS keeps global state).
Solve RunIpopt(const DriveModel& dm, const PlanRequest& r, double duration_s, bool free_time,
               const Collocation* warm);

/// The 1 ms samples of a converged collocation (the model integrated under
/// the held commands), and the plan's figures: largest |u|, |x|, force, the
/// energy and the largest defect.
void SamplePlan(const Rig& rig, Plan& plan, double max_voltage_v);

}  // namespace cpdip::swingup::detail
