#pragma once
/// @file
/// The paper's experiments as simulation configurations (Section 4): Fig 3's
/// switch-on test and Figs 6-8, with the eq 31 gains on the built-in rig.
/// The assumptions each one depends on travel with it.

#include <string>
#include <vector>

#include "cpdip/sim/simulator.hpp"

namespace cpdip {

/// "fig3", "fig6", "fig7", "fig7-literal", "fig8", "swingup" (from hanging, docs/swingup.md).
std::vector<std::string> PresetNames();
/// The preset's configuration; InputError naming the presets otherwise.
SimulationConfig Preset(const std::string& name);
/// The preset on `rig` (its physics, sensors and drive under the preset's
/// gain; the swing-up planned once, for it). `plan` false: the swing-up's
/// start without its plan (what a plant needs, `cpdip plant serve`).
SimulationConfig Preset(const std::string& name, const Rig& rig, bool plan = true);
/// Each preset's assumptions, printed with its results (the drive's line
/// for the built-in rig; PresetScenario and ReplaceRig state the one a
/// scenario runs, DriveAssumption).
std::vector<std::string> PresetAssumptions(const std::string& name);
/// The assumption "actuator: ..." that says which drive `config` runs: its
/// rig's [actuator] (force or speed mode, gain, force limit) and the
/// command's limit (the controller's, else the rig's).
std::string DriveAssumption(const SimulationConfig& config);

}  // namespace cpdip
