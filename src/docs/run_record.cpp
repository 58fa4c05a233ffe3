#include "cpdip/docs/run_record.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <sstream>

#include "cpdip/core/error.hpp"
#include "cpdip/io/csv_table.hpp"
#include "cpdip/io/rig_file.hpp"
#include "cpdip/loop/supervisor.hpp"
#include "cpdip/runtime/log.hpp"

namespace cpdip::docs {

namespace {

// the longest stretch of consecutive true flags: [first, last)
std::pair<std::size_t, std::size_t> Longest(const std::vector<bool>& on) {
  std::size_t best0 = 0, best1 = 0;
  for (std::size_t i = 0; i < on.size();) {
    if (!on[i]) {
      ++i;
      continue;
    }
    std::size_t j = i;
    while (j < on.size() && on[j]) ++j;
    if (j - i > best1 - best0) {
      best0 = i;
      best1 = j;
    }
    i = j;
  }
  return {best0, best1};
}

double PeriodOf(const std::vector<double>& t, const std::string& source) {
  if (t.size() < 2)
    throw InputError(fmt::format("{}: fewer than two periods the loop ran in", source));
  const double ts = (t.back() - t.front()) / static_cast<double>(t.size() - 1);
  if (!(ts > 0.0) || !std::isfinite(ts)) {
    throw InputError(fmt::format("{}: the periods' times do not increase", source));
  }
  for (std::size_t i = 1; i < t.size(); ++i) {
    if (std::abs(t[i] - t[i - 1] - ts) > 1e-3 * ts + 1e-6) {
      throw InputError(fmt::format(
          "{}: period {} at t = {} s is {} s after the one before, not the run's {} s: expected "
          "one record per period",
          source, i, t[i], t[i] - t[i - 1], ts));
    }
  }
  return ts;
}

}  // namespace

LoadedRun LoadRunLog(const std::filesystem::path& path) {
  const runlog::Scan scan = runlog::ScanFile(path);
  const std::string source = path.string();
  if (scan.first_damaged_byte) {
    throw InputError(fmt::format(
        "{}: damaged at byte {} ({}){}: `cpdip log recover` keeps the records before it", source,
        *scan.first_damaged_byte, scan.damage, scan.torn_tail ? ", a torn tail" : ""));
  }
  LoadedRun out;
  if (!scan.header_json.empty()) {
    const nlohmann::json h = nlohmann::json::parse(scan.header_json, nullptr, false);
    if (h.is_object() && h.contains("rig") && h["rig"].is_string()) {
      out.rig = ParseRig(h["rig"].get<std::string>(), source + " (its header's rig)");
    }
  }
  // the loop's longest run, its stale readings marked (the fit's windows
  // hold new ones only)
  std::vector<bool> running;
  for (const runlog::CycleRecord& c : scan.cycles) {
    running.push_back(c.supervisor == static_cast<std::uint8_t>(SupervisorState::kRunning));
  }
  // periods the runner passed over (an overrun) are in the stretch when
  // few: the drive held the command before them, their readings missing;
  // more than kMaxGap ends it
  constexpr std::uint64_t kMaxGap = 50;
  for (std::size_t i = 1; i < scan.cycles.size(); ++i) {
    const std::uint64_t step = scan.cycles[i].cycle - scan.cycles[i - 1].cycle;
    if (step == 0 || step > kMaxGap + 1) running[i] = false;
  }
  const auto [a, b] = Longest(running);
  if (b - a < 2) throw InputError(fmt::format("{}: no stretch of periods the loop ran in", source));
  RunRecord& r = out.run;
  r.source = source;
  for (std::size_t i = a; i < b; ++i) {
    const runlog::CycleRecord& c = scan.cycles[i];
    if (i > a) {
      const runlog::CycleRecord& before = scan.cycles[i - 1];
      for (std::uint64_t gap = before.cycle + 1; gap < c.cycle; ++gap) {
        r.t_s.push_back(r.t_s.back() +
                        (c.t_s - before.t_s) / static_cast<double>(c.cycle - before.cycle));
        r.u_v.push_back(r.u_v.back());
        r.measured.push_back(r.measured.back());
        r.estimate.push_back(r.estimate.back());
        r.fresh.push_back(false);
      }
    }
    r.t_s.push_back(c.t_s);
    r.u_v.push_back(c.u_v);
    r.measured.emplace_back(c.measured[0], c.measured[1], c.measured[2]);
    State e;
    for (int j = 0; j < 6; ++j) e[j] = c.estimate[j];
    r.estimate.push_back(e);
    r.fresh.push_back((c.flags & runlog::kCycleFresh) != 0);
  }
  r.period_s = PeriodOf(r.t_s, source);
  out.skipped = scan.cycles.size() - (b - a);
  return out;
}

LoadedRun LoadRunCsv(const std::filesystem::path& path) {
  const std::string source = path.string();
  const std::vector<std::string> names = {"t",        "u",        "x_meas",  "th1_meas",
                                          "th2_meas", "x_est",    "th1_est", "th2_est",
                                          "xd_est",   "th1d_est", "th2d_est"};
  const CsvColumns cols = ReadCsvColumns(path, names, true);
  const std::size_t n = cols.values[0].size();
  // the supervisor's state by name, when the file has the column (a log's export)
  std::vector<bool> running(n, true);
  const auto sup = std::find(cols.header.begin(), cols.header.end(), "supervisor");
  if (sup != cols.header.end()) {
    const auto at = static_cast<std::size_t>(sup - cols.header.begin());
    std::ifstream in(path);
    std::string line;
    std::size_t row = 0;
    bool header = true;
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#') continue;
      if (header) {
        header = false;
        continue;
      }
      std::stringstream ss(line);
      std::string cell;
      for (std::size_t c = 0; c <= at && std::getline(ss, cell, ','); ++c) {
      }
      if (row < n) running[row] = cell == "running";
      ++row;
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t c = 0; c < names.size(); ++c) {
      if (!std::isfinite(cols.values[c][i])) running[i] = false;  // an empty cell
    }
  }
  const auto [a, b] = Longest(running);
  if (b - a < 2) throw InputError(fmt::format("{}: no stretch of periods the loop ran in", source));
  LoadedRun out;
  RunRecord& r = out.run;
  r.source = source;
  for (std::size_t i = a; i < b; ++i) {
    r.t_s.push_back(cols.values[0][i]);
    r.u_v.push_back(cols.values[1][i]);
    r.measured.emplace_back(cols.values[2][i], cols.values[3][i], cols.values[4][i]);
    State e;
    for (int j = 0; j < 6; ++j) e[j] = cols.values[5 + static_cast<std::size_t>(j)][i];
    r.estimate.push_back(e);
  }
  r.period_s = PeriodOf(r.t_s, source);
  out.skipped = n - (b - a);
  return out;
}

}  // namespace cpdip::docs
