#include "plot.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "cpdip/core/error.hpp"
#include "cpdip/io/csv_table.hpp"
#include "cpdip/io/decimate.hpp"
#include "tools.hpp"

namespace cpdip::cli {
namespace {

namespace fs = std::filesystem;

bool EndsWith(const std::string& s, std::string_view tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

// a gnuplot single-quoted string: '' stands for '
std::string Quote(std::string_view s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out + "'";
}

// one colour per curve across the panels (Tableau 10)
constexpr std::array<const char*, 8> kCurveColors = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd",
                                                     "#ff7f0e", "#17becf", "#8c564b", "#e377c2"};

}  // namespace

std::string ColumnUnit(const std::string& name) {
  static const std::map<std::string, std::string> known = {
      {"t", "s"},
      {"x", "m"},
      {"th1", "rad"},
      {"th2", "rad"},
      {"xd", "m/s"},
      {"th1d", "rad/s"},
      {"th2d", "rad/s"},
      {"u", "V"},
      {"x_meas", "m"},
      {"th1_meas", "rad"},
      {"th2_meas", "rad"},
      {"x_est", "m"},
      {"th1_est", "rad"},
      {"th2_est", "rad"},
      {"xd_est", "m/s"},
      {"th1d_est", "rad/s"},
      {"th2d_est", "rad/s"},
      {"u_controller", "V"},
      {"latency_us", "us"},
      {"compute_us", "us"},
      {"measured", "rad"},
      {"fitted", "rad"},
      {"residual", "rad"},
  };
  if (const auto it = known.find(name); it != known.end()) return it->second;
  static const std::vector<std::pair<std::string, std::string>> suffixes = {
      {"_us", "us"}, {"_ms", "ms"},   {"_s", "s"},     {"_mm", "mm"},
      {"_m", "m"},   {"_deg", "deg"}, {"_rad", "rad"}, {"_v", "V"}};
  for (const auto& [suffix, unit] : suffixes) {
    if (EndsWith(name, suffix)) return unit;
  }
  return "";
}

PlotResult PlotCsv(const PlotRequest& q) {
  const bool png = EndsWith(q.out, ".png");
  if (!png && !EndsWith(q.out, ".svg")) {
    throw InputError(fmt::format("--out {}: expected a file name ending .svg or .png", q.out));
  }
  if (q.width_px < 200 || q.width_px > 10000) {
    throw InputError(fmt::format("--width {}: expected 200 to 10000 pixels", q.width_px));
  }
  std::vector<std::string> columns = q.columns;
  const bool defaulted = columns.empty();
  if (defaulted) {
    const CsvColumns header = ReadCsvColumns(q.csv, std::vector<std::string>{});
    for (const char* c : {"x", "th1", "th2", "u"}) {
      for (const std::string& h : header.header) {
        if (h == c) columns.push_back(h);
      }
    }
    if (columns.empty()) {
      for (const std::string& h : header.header) {
        if (h != q.x_column) columns.push_back(h);
      }
    }
  }
  std::vector<std::string> names = {q.x_column};
  for (const std::string& c : columns) {
    if (c == q.x_column) {
      throw InputError(fmt::format("--columns: '{}' is the time axis (--x)", c));
    }
    names.push_back(c);
  }
  const CsvColumns table = ReadCsvColumns(q.csv, names, /*allow_empty=*/true);
  // a default column empty in every row (a network plant's log has no true
  // state) is left out; one asked for is an error
  std::vector<std::size_t> use;
  for (std::size_t c = 1; c < names.size(); ++c) {
    bool any = false;
    for (double v : table.values[c]) any = any || std::isfinite(v);
    if (any) {
      use.push_back(c);
    } else if (!defaulted) {
      throw InputError(fmt::format("{}: column '{}' is empty in every row", q.csv, names[c]));
    }
  }
  if (use.empty()) {
    throw InputError(fmt::format("{}: none of the columns {} has a value; name some with --columns",
                                 q.csv, fmt::join(columns, ", ")));
  }
  // rows where the time and every plotted column are present
  std::vector<std::vector<double>> v(use.size() + 1);
  for (std::size_t r = 0; r < table.values[0].size(); ++r) {
    bool ok = std::isfinite(table.values[0][r]);
    for (std::size_t c : use) ok = ok && std::isfinite(table.values[c][r]);
    if (!ok) continue;
    v[0].push_back(table.values[0][r]);
    for (std::size_t k = 0; k < use.size(); ++k) v[k + 1].push_back(table.values[use[k]][r]);
  }
  if (v[0].size() < 2) {
    throw InputError(fmt::format("{}: {} row(s) with every plotted column; a figure needs 2", q.csv,
                                 v[0].size()));
  }
  for (std::size_t r = 1; r < v[0].size(); ++r) {
    if (v[0][r] < v[0][r - 1]) {
      throw InputError(fmt::format("{}: column '{}' decreases at data row {} ({} after {})", q.csv,
                                   q.x_column, r + 1, v[0][r], v[0][r - 1]));
    }
  }
  std::vector<std::span<const double>> peaks;
  for (std::size_t k = 1; k < v.size(); ++k) peaks.emplace_back(v[k]);
  const std::vector<std::size_t> keep = MinMaxDecimate(v[0], peaks, kPlotBuckets);

  PlotResult result;
  result.out = q.out;
  result.rows = v[0].size();
  result.plotted = keep.size();
  std::vector<std::string> panel_units;
  std::vector<std::vector<std::size_t>> panel_curves;  // indices into v
  for (std::size_t k = 0; k < use.size(); ++k) {
    const std::string name = names[use[k]];
    result.columns.push_back(name);
    const std::string unit = ColumnUnit(name);
    std::size_t p = 0;
    while (p < panel_units.size() && panel_units[p] != unit) ++p;
    if (p == panel_units.size()) {
      panel_units.push_back(unit);
      panel_curves.emplace_back();
    }
    panel_curves[p].push_back(k + 1);
  }
  result.panels = panel_units;

  TempDir tmp("plot");
  {
    std::ofstream data(tmp.path() / "data.csv");
    for (std::size_t i : keep) {
      data << fmt::format("{:.17g}", v[0][i]);
      for (std::size_t k = 1; k < v.size(); ++k) data << fmt::format(",{:.17g}", v[k][i]);
      data << '\n';
    }
    if (!data) throw InputError(fmt::format("cannot write in {}", tmp.path().string()));
  }
  const int panel_px = 230;
  const int height = 60 + panel_px * static_cast<int>(panel_units.size());
  const std::string x_unit = ColumnUnit(q.x_column);
  const std::string title = q.title.empty() ? fs::path(q.csv).filename().string() : q.title;
  std::ostringstream gp;
  gp << fmt::format(
      "set terminal svg size {},{} dynamic noenhanced font 'sans,12' background "
      "'#ffffff'\n",
      q.width_px, height);
  gp << "set output " << Quote((tmp.path() / "figure.svg").string()) << '\n';
  // the keys in the right margin, the same margins on every panel so that
  // their time axes line up
  gp << "set datafile separator ','\nset grid\nset key outside right top Left reverse\n";
  gp << "set lmargin at screen 0.11\nset rmargin at screen 0.80\n";
  gp << "set border lw 1\nset tics nomirror out\nset style line 1 lw 1.5\n";
  gp << fmt::format("set multiplot layout {},1 title {}\n", panel_units.size(), Quote(title));
  for (std::size_t p = 0; p < panel_units.size(); ++p) {
    const bool last = p + 1 == panel_units.size();
    gp << "set xlabel "
       << Quote(last ? (x_unit.empty() ? q.x_column : fmt::format("{} ({})", q.x_column, x_unit))
                     : std::string())
       << '\n';
    gp << "set ylabel " << Quote(panel_units[p].empty() ? "value" : panel_units[p]) << '\n';
    gp << "plot ";
    for (std::size_t c = 0; c < panel_curves[p].size(); ++c) {
      const std::size_t k = panel_curves[p][c];
      const std::string name = names[use[k - 1]];
      const std::string unit = ColumnUnit(name);
      gp << (c ? ", " : "") << Quote((tmp.path() / "data.csv").string())
         << fmt::format(" using 1:{} with lines lw 1.5 lc rgb '{}' title ", k + 1,
                        kCurveColors[(k - 1) % kCurveColors.size()])
         << Quote(unit.empty() ? name : fmt::format("{} ({})", name, unit));
    }
    gp << '\n';
  }
  gp << "unset multiplot\n";
  {
    std::ofstream script(tmp.path() / "figure.gp");
    script << gp.str();
  }
  const fs::path log = tmp.path() / "tool.log";
  if (RunTool({"gnuplot", (tmp.path() / "figure.gp").string()}, log, "gnuplot-nox") != 0 ||
      !fs::exists(tmp.path() / "figure.svg")) {
    throw ToolError(fmt::format("gnuplot failed on {}:\n{}", q.csv, Slurp(log)));
  }
  fs::path made = tmp.path() / "figure.svg";
  if (png) {
    made = tmp.path() / "figure.png";
    if (RunTool({"rsvg-convert", "--format=png", "--background-color=white",
                 "--output=" + made.string(), (tmp.path() / "figure.svg").string()},
                log, "librsvg2-bin") != 0 ||
        !fs::exists(made)) {
      throw ToolError(
          fmt::format("rsvg-convert failed on the figure of {}:\n{}", q.csv, Slurp(log)));
    }
  }
  std::error_code ec;
  fs::copy_file(made, q.out, fs::copy_options::overwrite_existing, ec);
  if (ec) throw InputError(fmt::format("--out {}: cannot write ({})", q.out, ec.message()));
  return result;
}

void PlotBasin(const std::string& csv, const std::string& out, const std::string& first,
               const std::string& second, const std::string& title) {
  TempDir tmp("plot");
  std::ostringstream gp;
  gp << "set terminal svg size 720,640 dynamic noenhanced font 'sans,12' background '#ffffff'\n";
  gp << "set output " << Quote((tmp.path() / "figure.svg").string()) << '\n';
  gp << "set datafile separator ','\nset title " << Quote(title) << '\n';
  gp << "set xlabel " << Quote(first) << "\nset ylabel " << Quote(second) << '\n';
  gp << "set cbrange [0:1]\nset palette defined (0 '#d62728', 1 '#2ca02c')\nunset colorbox\n";
  gp << "set key outside right top\nset size ratio -1\nset tics out nomirror\n";
  // the two key entries: coloured squares off the plot's range
  gp << "plot " << Quote(csv) << " skip 1 using 3:4:5 with image notitle, "
     << "NaN with boxes fs solid lc rgb '#2ca02c' title 'caught', "
     << "NaN with boxes fs solid lc rgb '#d62728' title 'not caught'\n";
  {
    std::ofstream script(tmp.path() / "figure.gp");
    script << gp.str();
  }
  const fs::path log = tmp.path() / "tool.log";
  if (RunTool({"gnuplot", (tmp.path() / "figure.gp").string()}, log, "gnuplot-nox") != 0 ||
      !fs::exists(tmp.path() / "figure.svg")) {
    throw ToolError(fmt::format("gnuplot failed on {}:\n{}", csv, Slurp(log)));
  }
  std::error_code ec;
  fs::copy_file(tmp.path() / "figure.svg", out, fs::copy_options::overwrite_existing, ec);
  if (ec) throw InputError(fmt::format("--out {}: cannot write ({})", out, ec.message()));
}

}  // namespace cpdip::cli
