// cpdip codegen controller: the scenario's controller as C99 for the rig's
// own board (issue 28, docs/codegen.md).

#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <iostream>

#include "cli_util.hpp"
#include "commands.hpp"
#include "cpdip/codegen/controller.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/docs/codegen.hpp"

namespace cpdip::cli {

namespace {

struct CodegenOptions {
  std::string scenario, preset, params, precision = "double", name = "cpdip_ctl", out, estimator;
  bool json = false;
};

void WriteFile(const std::filesystem::path& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f << text;
  f.close();
  if (!f) throw InputError(fmt::format("--out: could not write {}", path.string()));
}

void RunCodegenController(const CodegenOptions& o) {
  codegen::ValidatePrefix(o.name);
  const CodegenInputs in =
      ResolveCodegenInputs(o.scenario, o.preset, o.params, o.estimator, o.precision,
                           " --name " + o.name + " --out " + o.out);
  const Scenario& s = in.scenario;
  const codegen::ControllerSpec& spec = in.spec;
  const codegen::GeneratedController g = codegen::GenerateController(
      spec, o.precision == "float" ? codegen::Precision::kFloat : codegen::Precision::kDouble,
      o.name);
  const std::filesystem::path dir(o.out);
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir)) {
    throw InputError(fmt::format("--out {}: could not make the folder ({})", o.out,
                                 ec ? ec.message() : "a file is in the way"));
  }
  WriteFile(dir / g.header_name, g.header);
  WriteFile(dir / g.source_name, g.source);
  if (o.json) {
    nlohmann::json j;
    j["header"] = (dir / g.header_name).string();
    j["source"] = (dir / g.source_name).string();
    j["precision"] = o.precision;
    j["name"] = o.name;
    j["scenario"] = s.name;
    j["period_s"] = spec.controller.period_s;
    j["plan_samples"] = spec.controller.tracking ? spec.controller.tracking->samples() : 0;
    EmitJson(j);
  } else {
    std::cout << fmt::format("wrote {} and {} ({}, the controller of {})\n",
                             (dir / g.header_name).string(), (dir / g.source_name).string(),
                             o.precision, s.name);
  }
}

}  // namespace

void AddCodegenCommand(CLI::App& app) {
  CLI::App* cg = app.add_subcommand(
      "codegen", "code for the rig's own hardware: the controller as C99 (docs/codegen.md)");
  cg->require_subcommand(1);
  static CodegenOptions o;
  CLI::App* c = cg->add_subcommand(
      "controller",
      "the scenario's controller as one C99 header and source: counts to angles, eq 32's "
      "filters, u = -K (xh - x_ref), the voltage and slew limits, the supervisor with its "
      "latched trip (and a swing-up's plan and gains as tables)");
  c->add_option("scenario", o.scenario, "scenario file (TOML); default the fig6 preset");
  c->add_option("--preset", o.preset, "fig3, fig6 (default), fig7, fig7-literal, fig8, swingup");
  AddEstimatorOption(c, o.estimator);
  c->add_option("--params", o.params, "rig file (TOML): its encoders, filters and drive");
  c->add_option("--precision", o.precision,
                "double (bit for bit the C++ controller) or float (a single-precision FPU)")
      ->check(CLI::IsMember({"double", "float"}));
  c->add_option("--name", o.name,
                "the prefix of every name in the code and of the files (default cpdip_ctl)");
  c->add_option("--out", o.out, "the folder to write PREFIX.h and PREFIX.c into")->required();
  c->add_flag("--json", o.json, "what was written, as JSON on stdout");
  c->callback([] { RunCodegenController(o); });
}

}  // namespace cpdip::cli
