// cpdip reproduce: the paper's pipeline end to end, one stage after another.
//
// Stages so far: 1 the rig and its assumptions, 2 the linearisation and the
// open-loop poles, 3 the equivalent circuits (Table 2 beside the paper's
// printed values and the exact circuit), 4 the LQR design of Section 3 beside
// the paper's two printed gains, 5 the experiments of Section 4 simulated,
// 6 the free-swing identification of Section 2.3 (eq 24) on synthetic swings,
// 7 the design and the experiments on this rig beside the identified geometry.
// Each later part appends its stage.

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <Eigen/LU>
#include <iostream>
#include <limits>

#include "cli_util.hpp"
#include "commands.hpp"
#include "cpdip/docs/reproduce.hpp"

namespace cpdip::cli {
namespace {

struct ReproduceOptions {
  std::string params;
  bool json = false;
};

void RunReproduce(const ReproduceOptions& o) {
  const Rig rig = LoadRigOption(o.params);
  if (o.json) {
    std::ostringstream text;
    EmitJson(docs::ReproduceDocument(rig, text));
    return;
  }
  // the text stage by stage as each is done (the last ones simulate and fit)
  std::cout << "cpdip reproduce: " << docs::kPaperTitle << "\n\n" << std::flush;
  docs::ReproduceDocument(rig, std::cout);
}

}  // namespace

void AddReproduceCommand(CLI::App& app) {
  static ReproduceOptions rep;
  CLI::App* r = app.add_subcommand("reproduce", "Run the paper's pipeline end to end and report");
  r->add_option("--params", rep.params, "rig file (TOML); the built-in rig when absent");
  r->add_flag("--json", rep.json, "the report as JSON");
  r->callback([] { RunReproduce(rep); });
}

}  // namespace cpdip::cli
