// cpdip log check | recover | export: the runtime's crash-safe log.

#include <fmt/format.h>

#include <fstream>
#include <iostream>

#include "cli_util.hpp"
#include "commands.hpp"
#include "cpdip/core/error.hpp"
#include "cpdip/io/mat_file.hpp"
#include "cpdip/runtime/log.hpp"

namespace cpdip::cli {
namespace {

struct LogOptions {
  std::string file, out, csv, mat;
  bool json = false;
};

nlohmann::json ScanJson(const std::string& path, const runlog::Scan& s) {
  nlohmann::json j;
  j["path"] = path;
  j["whole"] = !s.first_damaged_byte.has_value();
  j["records"] = s.records;
  j["cycles"] = s.cycles.size();
  j["events"] = s.events.size();
  // a tuned run's parameter changes, by verdict
  std::uint64_t verdicts[5] = {};
  for (const runlog::ParamRecord& p : s.params) ++verdicts[std::min<std::uint8_t>(p.verdict, 4)];
  j["parameter_changes"] = {{"records", s.params.size()},
                            {"accepted", verdicts[1]},
                            {"refused", verdicts[2]},
                            {"applied", verdicts[3]},
                            {"reverted", verdicts[4]}};
  j["bytes"] = s.file_bytes;
  j["valid_bytes"] = s.valid_bytes;
  j["first_damaged_byte"] =
      s.first_damaged_byte ? nlohmann::json(*s.first_damaged_byte) : nlohmann::json(nullptr);
  j["torn_tail"] = s.torn_tail;
  j["damage"] = s.first_damaged_byte ? nlohmann::json(s.damage) : nlohmann::json(nullptr);
  if (s.cycles.empty()) {
    j["time_span_s"] = nullptr;
  } else {
    j["time_span_s"] = {s.cycles.front().t_s, s.cycles.back().t_s};
  }
  j["first_cycle"] =
      s.cycles.empty() ? nlohmann::json(nullptr) : nlohmann::json(s.cycles.front().cycle);
  j["last_cycle"] =
      s.cycles.empty() ? nlohmann::json(nullptr) : nlohmann::json(s.cycles.back().cycle);
  j["last_u_v"] = s.cycles.empty() ? nlohmann::json(nullptr) : nlohmann::json(s.cycles.back().u_v);
  nlohmann::json gaps = nlohmann::json::array();
  for (const auto& [after, count] : s.sequence_gaps) gaps.push_back({after, count});
  j["sequence_gaps"] = gaps;
  j["skipped_cycles"] = s.skipped_cycles;
  nlohmann::json header = nullptr;
  if (!s.header_json.empty()) {
    header = nlohmann::json::parse(s.header_json, nullptr, false);
    if (header.is_discarded()) header = nullptr;
  }
  j["header"] = header;
  return j;
}

std::string ScanText(const nlohmann::json& j) {
  std::string out =
      fmt::format("{}: {} ({} records: {} cycles, {} events; {} bytes)\n",
                  j["path"].get<std::string>(), j["whole"].get<bool>() ? "whole" : "damaged",
                  j["records"].get<std::uint64_t>(), j["cycles"].get<std::uint64_t>(),
                  j["events"].get<std::uint64_t>(), j["bytes"].get<std::uint64_t>());
  if (!j["time_span_s"].is_null()) {
    out += fmt::format("  time span {:.3f} .. {:.3f} s, cycles {} .. {}, {} skipped\n",
                       j["time_span_s"][0].get<double>(), j["time_span_s"][1].get<double>(),
                       j["first_cycle"].get<std::uint64_t>(), j["last_cycle"].get<std::uint64_t>(),
                       j["skipped_cycles"].get<std::uint64_t>());
  }
  out += fmt::format("  record sequence gaps: {}\n", j["sequence_gaps"].size());
  if (const auto& p = j["parameter_changes"]; p["records"].get<std::uint64_t>() > 0) {
    out += fmt::format(
        "  parameter changes: {} records ({} accepted, {} refused, {} applied, {} reverted)\n",
        p["records"].get<std::uint64_t>(), p["accepted"].get<std::uint64_t>(),
        p["refused"].get<std::uint64_t>(), p["applied"].get<std::uint64_t>(),
        p["reverted"].get<std::uint64_t>());
  }
  if (!j["whole"].get<bool>()) {
    out += fmt::format("  first damaged byte {}: {}{}\n",
                       j["first_damaged_byte"].get<std::uint64_t>(), j["damage"].get<std::string>(),
                       j["torn_tail"].get<bool>() ? " (a torn tail)" : "");
  }
  if (!j["header"].is_null() && j["header"].contains("program")) {
    out += fmt::format("  written by {}\n", j["header"]["program"].get<std::string>());
  }
  return out;
}

}  // namespace

void AddLogCommand(CLI::App& app) {
  static LogOptions o;
  CLI::App* log =
      app.add_subcommand("log", "Check, recover or export a runtime log (cpdip run --log)");
  log->require_subcommand(1);

  CLI::App* check = log->add_subcommand(
      "check", "Records, time span, gaps and the first damaged byte (exit 1 if damaged)");
  check->add_option("file", o.file, "the log")->required();
  check->add_flag("--json", o.json, "as JSON on stdout");
  check->callback([] {
    const runlog::Scan s = runlog::ScanFile(o.file);
    const nlohmann::json j = ScanJson(o.file, s);
    if (o.json) {
      EmitJson(j);
    } else {
      std::cout << ScanText(j);
    }
    if (s.first_damaged_byte) throw ExitStatus{1};
  });

  CLI::App* recover = log->add_subcommand(
      "recover", "Copy every whole record before the first damaged byte (a torn tail) to --out");
  recover->add_option("file", o.file, "the damaged log")->required();
  recover->add_option("--out", o.out, "the recovered log")->required();
  recover->add_flag("--json", o.json, "what was kept, as JSON on stdout");
  recover->callback([] {
    std::error_code same_error;
    if (std::filesystem::equivalent(o.file, o.out, same_error)) {
      throw InputError(fmt::format("--out {}: the same file as the input", o.out));
    }
    const runlog::Scan s = runlog::Recover(o.file, o.out);
    nlohmann::json j = ScanJson(o.file, s);
    j["out"] = o.out;
    j["kept_bytes"] = s.valid_bytes;
    j["dropped_bytes"] = s.file_bytes - s.valid_bytes;
    if (o.json) {
      EmitJson(j);
    } else {
      std::cout << fmt::format("{}: kept {} records ({} bytes), dropped {} bytes; wrote {}\n",
                               o.file, s.records, s.valid_bytes, s.file_bytes - s.valid_bytes,
                               o.out);
    }
  });

  CLI::App* exp = log->add_subcommand(
      "export",
      "The cycle records as CSV (trajectory.csv's columns, then the runtime's), the events "
      "and parameter changes beside them (FILE.events.csv; in the .mat as event_*)");
  exp->add_option("file", o.file, "the log")->required();
  exp->add_option("--csv", o.csv, "the CSV file to write");
  exp->add_option("--mat", o.mat,
                  "the .mat file to write (MATLAB, Octave): the CSV's columns by name");
  exp->callback([] {
    if (o.csv.empty() && o.mat.empty()) throw InputError("give --csv FILE, --mat FILE or both");
    const runlog::Scan s = runlog::ScanFile(o.file);
    const std::string damaged =
        s.first_damaged_byte ? " (the log is damaged: rows up to the damage)" : "";
    if (!o.csv.empty()) {
      std::ofstream f(o.csv, std::ios::binary);
      f << runlog::FormatCsv(s);
      f.close();
      if (!f) throw InputError(fmt::format("--csv {}: cannot write", o.csv));
      std::cout << fmt::format("wrote {} rows to {}{}\n", s.cycles.size(), o.csv, damaged);
      // the events beside: run.csv -> run.events.csv
      std::filesystem::path events(o.csv);
      events.replace_extension();
      events += ".events.csv";
      std::ofstream g(events, std::ios::binary);
      g << runlog::FormatEventsCsv(s);
      g.close();
      if (!g) throw InputError(fmt::format("{}: cannot write", events.string()));
      std::cout << fmt::format("wrote {} events to {}\n", s.events.size() + s.params.size(),
                               events.string());
    }
    if (!o.mat.empty()) {
      mat::WriteLogMat(o.mat, s);
      std::cout << fmt::format("wrote {} rows to {}{}\n", s.cycles.size(), o.mat, damaged);
    }
  });
}

}  // namespace cpdip::cli
