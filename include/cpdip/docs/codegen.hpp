#pragma once
// `cpdip codegen controller`'s input from a scenario: the controller and the
// supervisor `cpdip run` would run (RunnerConfigFor), with where each part
// came from, for the generated code's comments (docs/codegen.md).

#include <string>

#include "cpdip/codegen/controller.hpp"
#include "cpdip/io/scenario_file.hpp"

namespace cpdip::docs {

/// The spec of a resolved scenario. `rig_source`: where its rig came from
/// ("" : the scenario's own `rig`, else the built-in rig); `command` and
/// `program` go into the header's first lines.
codegen::ControllerSpec CodegenSpecFor(const Scenario& scenario, const std::string& rig_source,
                                       const std::string& command, const std::string& program);

}  // namespace cpdip::docs
