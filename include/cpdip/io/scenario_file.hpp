#pragma once
/// @file
/// Scenario files: one simulated experiment in TOML.
///
/// ```toml
/// preset = "fig6"            # optional: start from a built-in scenario
/// rig = "my-rig.toml"        # optional: a rig file, relative to this file
/// duration = 20.0            # s
/// seed = 1                   # noise generator seed (whole number >= 0)
/// period = 0.001             # controller sample period, s
/// substeps = 4               # RK4 steps per period
/// plant = "el"               # "el" (Euler-Lagrange) or "bm" (Brayton-Moser)
/// integrator = "rk4"         # "rk4" (substeps fixed steps) or "dopri" (adaptive, rtol 1e-10)
/// ideal = false              # exact full-state feedback, no signal chain
/// initial_state = [0, 0.02, -0.02, 0, 0, 0]   # x, th1, th2, xd, th1d, th2d (SI)
/// reference = [0, 0, 0, 0, 0, 0]
/// [controller]               # either a gain ...
/// gain = [31.6228, -152.298, -363.5368, 28.6113, -40.1372, -25.3043]
/// # ... or an LQR design: model = "el", q = [6 numbers], r = 0.01, discrete = false,
/// # with bryson = [0.3, 0.1, 0.02, inf, 1, 1] and umax = 10 in place of q and r
/// [noise]
/// variance = [1e-6, 1e-5, 1e-5]   # m^2, rad^2, rad^2
/// [disturbance]
/// impulse_amplitude = 1.0    # V, added to the command; impulse_period, impulse_width,
///                            # impulse_start (s); pulse_force (N), pulse_start, pulse_duration (s)
/// [limits]
/// angle_deg = 30.0           # |th1| or |th1 + th2| beyond this: fallen
/// rail = 0.5                 # |x| beyond this, m: off the rail
/// ```
/// Every key is optional; absent keys keep the preset's value (fig6's when
/// there is no `preset`). Unknown keys, wrong types and bad values are refused as
/// `FILE:LINE: KEY = VALUE: expected WHAT`.

#include <filesystem>
#include <string>
#include <vector>

#include "cpdip/sim/simulator.hpp"

namespace cpdip {

struct Scenario {
  std::string name;
  SimulationConfig config;
  std::vector<std::string> assumptions;
};

/// The built-in preset as a Scenario (config, name, assumptions).
Scenario PresetScenario(const std::string& name);

/// Parses scenario text; `source` names it in messages, `base_dir` resolves a
/// relative `rig` path.
Scenario ParseScenario(std::string_view text, std::string_view source,
                       const std::filesystem::path& base_dir);
Scenario LoadScenarioFile(const std::filesystem::path& path);

}  // namespace cpdip
