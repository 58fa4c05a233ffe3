#include "cli_util.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <iostream>

#include "cpdip/core/error.hpp"
#include "cpdip/docs/codegen.hpp"
#include "cpdip/io/rig_file.hpp"

namespace cpdip::cli {

std::vector<double> ParseNumberList(std::string_view option, std::string_view text,
                                    std::size_t count, bool allow_inf) {
  std::vector<double> values;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = std::min(text.find(',', start), text.size());
    std::string_view item = text.substr(start, comma - start);
    while (!item.empty() && item.front() == ' ') item.remove_prefix(1);
    while (!item.empty() && item.back() == ' ') item.remove_suffix(1);
    if (!item.empty() && item.front() == '+') item.remove_prefix(1);
    double v = 0.0;
    const auto [end, ec] = std::from_chars(item.data(), item.data() + item.size(), v);
    if (item.empty() || ec != std::errc() || end != item.data() + item.size()) {
      throw InputError(fmt::format("{}: item {} \"{}\" is not a number (in \"{}\")", option,
                                   values.size() + 1, item, text));
    }
    if (std::isnan(v) || (std::isinf(v) && !(allow_inf && v > 0))) {
      throw InputError(fmt::format("{}: item {} = {}: expected a finite number{}", option,
                                   values.size() + 1, item, allow_inf ? " or inf" : ""));
    }
    values.push_back(v);
    start = comma + 1;
  }
  if (count != 0 && values.size() != count) {
    throw InputError(fmt::format("{}: expected {} comma-separated numbers, got {} (\"{}\")", option,
                                 count, values.size(), text));
  }
  return values;
}

Rig LoadRigOption(const std::string& path) {
  return path.empty() ? DefaultRig() : LoadRigFile(path);
}

void SetRigOption(Scenario& scenario, const std::string& path) {
  ReplaceRig(scenario, LoadRigOption(path));
}

void EmitJson(const nlohmann::json& doc) {
  CheckFinite(doc, "$");
  std::cout << doc.dump(2) << '\n';
}

LoggedRunFit FitLoggedRun(const std::string& log, const std::string& csv, const std::string& params,
                          const std::string& keys, LogFitOptions options,
                          std::string_view log_option, std::string_view csv_option) {
  if (!log.empty() && !csv.empty()) {
    throw InputError(fmt::format("give {} or {}, not both", log_option, csv_option));
  }
  if (keys.empty()) {
    throw InputError(fmt::format("--fit KEY,...: expected the rig keys to fit, some of {}",
                                 fmt::join(FittableKeys(), ", ")));
  }
  LoggedRunFit out{log.empty() ? LoadRunCsv(csv) : LoadRunLog(log), Rig{}, LogFit{}};
  // the rig to start from: --params, else the log's own, else the built-in one
  out.start = !params.empty() ? LoadRigOption(params) : out.loaded.rig.value_or(LoadRigOption(""));
  options.keys.clear();
  for (std::size_t pos = 0; pos <= keys.size();) {
    std::size_t comma = keys.find(',', pos);
    if (comma == std::string::npos) comma = keys.size();
    options.keys.push_back(keys.substr(pos, comma - pos));
    pos = comma + 1;
  }
  out.fit = FitLog(out.start, out.loaded.run, options);
  return out;
}

CodegenInputs ResolveCodegenInputs(const std::string& file, const std::string& preset,
                                   const std::string& params, const std::string& estimator,
                                   const std::string& precision, const std::string& tail) {
  Scenario s = ResolveScenario(file, preset, "", "", 0.0, false, false, estimator, params);
  if (s.config.replanning) {
    throw InputError(fmt::format(
        "scenario {}: [swingup] replan_interval = {} s: a board cannot run the planner (IPOPT); "
        "generate the fixed plan (replan_interval = 0) and replan on the host, or not at all",
        s.name, s.config.replanning->interval_s));
  }
  // the command that gives this code again, from the options (not argv: the
  // same inputs always print the same line)
  std::string command = "cpdip codegen controller";
  if (!file.empty()) command += " " + file;
  if (!preset.empty()) command += " --preset " + preset;
  if (!params.empty()) command += " --params " + params;
  if (!estimator.empty()) command += " --estimator " + estimator;
  command += " --precision " + precision + tail;
  codegen::ControllerSpec spec = docs::CodegenSpecFor(s, params, command, VersionText());
  return {std::move(s), std::move(spec)};
}

}  // namespace cpdip::cli
