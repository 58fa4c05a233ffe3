// cpdip excite: the amplitude of a scenario's [excitation] that keeps the
// cart within a share of the rail on the model (issue 39,
// docs/identification.md).

#include <iostream>

#include "cli_util.hpp"
#include "commands.hpp"
#include "cpdip/docs/excite.hpp"

namespace cpdip::cli {

namespace {

struct ExciteOptions {
  std::string scenario, preset, params;
  double rail_fraction = 0.3;
  bool json = false;
};

void RunExcite(const ExciteOptions& o) {
  const Scenario s = ResolveScenario(o.scenario, o.preset, "", "", 0.0, false, false, "", o.params);
  const docs::ExcitationDesign d = docs::DesignExcitation(s, o.rail_fraction);
  if (o.json) {
    EmitJson(docs::ExcitationDesignJson(d));
  } else {
    std::cout << docs::ExcitationDesignText(d);
  }
}

}  // namespace

void AddExciteCommand(CLI::App& app) {
  static ExciteOptions o;
  CLI::App* c = app.add_subcommand(
      "excite",
      "the amplitude of the scenario's [excitation] that keeps the cart within a share of the "
      "rail on the model, noise left out (docs/identification.md)");
  c->add_option("scenario", o.scenario, "scenario file (TOML) with an [excitation]");
  c->add_option("--preset", o.preset, "a preset instead of a file (it needs an [excitation])");
  c->add_option("--params", o.params, "rig file (TOML) for the model");
  c->add_option("--rail-fraction", o.rail_fraction,
                "the share of the rail's half travel the cart may use (default 0.3)");
  c->add_flag("--json", o.json, "machine-readable JSON on stdout");
  c->callback([] { RunExcite(o); });
}

}  // namespace cpdip::cli
