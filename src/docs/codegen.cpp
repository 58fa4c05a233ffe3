#include "cpdip/docs/codegen.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "cpdip/docs/run.hpp"

namespace cpdip::docs {

codegen::ControllerSpec CodegenSpecFor(const Scenario& s, const std::string& rig_source,
                                       const std::string& command, const std::string& program) {
  ValidateSimulation(s.config);
  const rt::RunnerConfig run = RunnerConfigFor(s.config);
  codegen::ControllerSpec spec;
  spec.controller = run.controller;
  spec.limits = run.limits;
  spec.name = s.name;
  spec.rig_source = !rig_source.empty() ? rig_source
                    : !s.rig.empty()    ? s.rig
                                        : std::string("the built-in rig (rigs/paper.toml)");
  if (s.design) {
    const ControllerDesignSpec& d = *s.design;
    spec.gain_source =
        fmt::format("designed by the scenario's [controller]: {} LQR on the {} model{}, {}R = {}",
                    d.discrete ? "discrete (ZOH at Ts)" : "continuous", d.model,
                    d.actuator.empty() ? "" : " with the " + d.actuator + " drive",
                    d.bryson ? fmt::format("Bryson's rule on errors [{}] and {} V, ",
                                           fmt::join(*d.bryson, ", "), d.umax)
                             : fmt::format("Q = diag({}), ", fmt::join(d.q, ", ")),
                    d.r);
  } else if (!s.preset.empty()) {
    spec.gain_source = "the " + s.preset + " preset's gain (its assumptions below say whose)";
  } else {
    spec.gain_source = "the scenario's [controller] gain";
  }
  spec.assumptions = s.assumptions;
  spec.command = command;
  spec.program = program;
  return spec;
}

}  // namespace cpdip::docs
