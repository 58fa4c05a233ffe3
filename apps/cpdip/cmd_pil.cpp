// cpdip pil: the generated controller on an emulated board, in the loop with
// the scenario's simulated rig (docs/codegen.md, "Processor in the loop").

#include <fmt/format.h>

#include <filesystem>
#include <iostream>
#include <sstream>

#include "cli_util.hpp"
#include "commands.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/io/trajectory_file.hpp"
#include "pil.hpp"

namespace cpdip::cli {

namespace {

struct PilOptions {
  std::string scenario, preset, params, precision = "float", board = "mps2-an386", out, estimator;
  std::string target_cflags;
  double duration_s = 0.0;
  bool duration_given = false;
  bool json = false;
};

nlohmann::json ResultJson(const Scenario& s, const PilResult& r) {
  nlohmann::json j;
  j["scenario"] = s.name;
  j["board"] = r.board;
  j["cpu"] = r.cpu;
  j["precision"] = r.precision;
  j["periods"] = r.periods;
  j["equal_host"] = r.equal_host;
  if (r.equal_cpp >= 0) {
    j["equal_cpp"] = r.equal_cpp;
  } else {
    j["equal_cpp"] = nullptr;  // a float Kalman filter: no a-priori bound to hold it to
  }
  if (r.first_mismatch) {
    const PilMismatch& m = *r.first_mismatch;
    j["first_mismatch"] = {{"period", m.period}, {"against", m.against}, {"what", m.what},
                           {"target", m.target}, {"want", m.want},       {"bound", m.bound}};
  } else {
    j["first_mismatch"] = nullptr;
  }
  j["instructions_per_period"] = {{"max", r.instructions_max}, {"mean", r.instructions_mean}};
  j["stack_bytes"] = r.stack_bytes;
  j["stack_painted_bytes"] = r.stack_painted;
  j["state_bytes"] = r.state_bytes;
  j["balanced"] = r.balanced;
  j["fell"] = r.fell;
  if (r.fell) j["fell_reason"] = r.fell_reason;
  j["trip"] = r.trip_name;
  if (r.swingup) j["caught"] = r.caught;
  j["wall_s"] = r.wall_s;
  return j;
}

void RunPilCommand(const PilOptions& o) {
  CodegenInputs in = ResolveCodegenInputs(o.scenario, o.preset, o.params, o.estimator, o.precision,
                                          " --name cpdip_ctl");
  PilRequest q;
  q.spec = std::move(in.spec);
  q.precision = o.precision == "double" ? codegen::Precision::kDouble : codegen::Precision::kFloat;
  q.board = o.board;
  {
    std::istringstream words(o.target_cflags);
    for (std::string w; words >> w;) q.target_cflags.push_back(w);
  }
  q.duration_s = o.duration_given ? o.duration_s : in.scenario.config.duration_s;
  q.scenario = std::move(in.scenario);
  const PilResult r = RunPil(q);
  if (!o.out.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(o.out, ec);
    if (ec || !std::filesystem::is_directory(o.out)) {
      throw InputError(fmt::format("--out {}: could not make the folder ({})", o.out,
                                   ec ? ec.message() : "a file is in the way"));
    }
    WriteTrajectoryCsv(std::filesystem::path(o.out) / "trajectory.csv", r.trajectory);
  }
  if (o.json) {
    EmitJson(ResultJson(q.scenario, r));
  } else {
    std::cout << fmt::format(
        "pil: {} ({}), {} on {}: {} periods in {:.1f} s\n"
        "  equal to the host build: {} of {}\n",
        q.scenario.name, r.precision, r.board, r.cpu, r.periods, r.wall_s, r.equal_host, r.periods);
    if (r.equal_cpp >= 0) {
      std::cout << fmt::format("  equal to the C++ controller ({}): {} of {}\n",
                               r.precision == "double" ? "bit for bit" : "within the float bound",
                               r.equal_cpp, r.periods);
    } else {
      std::cout << "  the C++ controller: not compared (a float Kalman filter has no a-priori "
                   "bound: docs/codegen.md)\n";
    }
    std::cout << fmt::format(
        "  instructions per period: mean {:.1f}, max {:.0f}; stack {} bytes; state {} bytes\n"
        "  {}\n",
        r.instructions_mean, r.instructions_max, r.stack_bytes, r.state_bytes,
        r.balanced ? (r.swingup ? "caught and balanced" : "balanced")
                   : (r.fell ? "fell: " + r.fell_reason : "tripped: " + r.trip_name));
    if (!o.out.empty()) std::cout << fmt::format("wrote {}/trajectory.csv\n", o.out);
  }
  if (r.first_mismatch) {
    const PilMismatch& m = *r.first_mismatch;
    std::cerr << fmt::format(
        "cpdip: pil: period {}: the target's {} {:.17g}, the {}'s {:.17g}{}\n", m.period, m.what,
        m.target, m.against == "host" ? "host build" : "C++ controller", m.want,
        m.bound > 0.0 ? fmt::format(" (bound {:.3g} V)", m.bound) : std::string());
    throw ExitStatus{1};
  }
}

}  // namespace

void AddPilCommand(CLI::App& app) {
  static PilOptions o;
  CLI::App* c = app.add_subcommand(
      "pil",
      "processor in the loop: the generated controller on an emulated board (qemu), the "
      "scenario's rig simulated here and driven by the board's commands, every period compared "
      "with the same C on this host and with the C++ controller (docs/codegen.md)");
  c->add_option("scenario", o.scenario, "scenario file (TOML); default the fig6 preset");
  c->add_option("--preset", o.preset, "fig3, fig6 (default), fig7, fig7-literal, fig8, swingup");
  AddEstimatorOption(c, o.estimator);
  c->add_option("--params", o.params, "rig file (TOML): its encoders, filters and drive");
  c->add_option("--precision", o.precision, "float (default) or double")
      ->check(CLI::IsMember({"double", "float"}));
  c->add_option("--board", o.board,
                "mps2-an386 (Cortex-M4F, default) or mps2-an500 (Cortex-M7, double FPU)");
  CLI::Option* duration =
      c->add_option("--duration", o.duration_s, "length of the run, s (default the scenario's)");
  c->add_option("--target-cflags", o.target_cflags,
                "more flags for arm-none-eabi-gcc, after the image's own (-O2 -std=c99): -O3, or "
                "-ffp-contract=fast to see what fused multiply-adds change");
  c->add_option("--out", o.out, "write DIR/trajectory.csv (for report and plot)");
  c->add_flag("--json", o.json, "the result as JSON on stdout");
  c->callback([duration] {
    o.duration_given = duration->count() > 0;
    RunPilCommand(o);
  });
}

}  // namespace cpdip::cli
