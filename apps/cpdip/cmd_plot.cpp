// cpdip plot: a figure for a paper or a slide from any trajectory.csv or
// exported runtime log (plot.hpp).

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <filesystem>
#include <iostream>

#include "cli_util.hpp"
#include "commands.hpp"
#include "cpdip/core/error.hpp"
#include "plot.hpp"

namespace cpdip::cli {
namespace {

struct PlotOptions {
  std::string csv, out, columns, x = "t", title;
  int width = 960;
  bool json = false;
};

void RunPlot(const PlotOptions& o) {
  PlotRequest q;
  q.csv = o.csv;
  q.out = o.out.empty() ? std::filesystem::path(o.csv).replace_extension(".svg").string() : o.out;
  q.x_column = o.x;
  q.title = o.title;
  q.width_px = o.width;
  if (!o.columns.empty()) {
    std::size_t start = 0;
    while (start <= o.columns.size()) {
      const std::size_t end = std::min(o.columns.find(',', start), o.columns.size());
      const std::string name = o.columns.substr(start, end - start);
      if (name.empty()) {
        throw InputError(fmt::format("--columns {}: an empty column name", o.columns));
      }
      q.columns.push_back(name);
      start = end + 1;
    }
  }
  const PlotResult r = PlotCsv(q);
  if (o.json) {
    EmitJson({{"out", r.out},
              {"columns", r.columns},
              {"panels", r.panels},
              {"rows", r.rows},
              {"plotted_rows", r.plotted},
              {"decimation", fmt::format("min/max over {} buckets", kPlotBuckets)}});
  } else {
    std::cout << fmt::format("wrote {}: {} against {} ({} rows, {} after min/max decimation)\n",
                             r.out, fmt::join(r.columns, ", "), q.x_column, r.rows, r.plotted);
  }
}

}  // namespace

void AddPlotCommand(CLI::App& app) {
  static PlotOptions opt;
  CLI::App* p = app.add_subcommand(
      "plot", "Draw columns of a trajectory.csv or exported log as an SVG or PNG figure");
  p->add_option("file", opt.csv, "the CSV file (a header line, then numbers)")->required();
  p->add_option("--out", opt.out, "FIG.svg or FIG.png (default: the CSV's name with .svg)");
  p->add_option("--columns", opt.columns,
                "comma-separated columns to draw (default: x, th1, th2, u); one panel per unit");
  p->add_option("--x", opt.x, "the time column (default t)");
  p->add_option("--title", opt.title, "the figure's title (default: the file's name)");
  p->add_option("--width", opt.width, "width in pixels (default 960)");
  p->add_flag("--json", opt.json, "say what was drawn as JSON");
  p->callback([] { RunPlot(opt); });
}

}  // namespace cpdip::cli
