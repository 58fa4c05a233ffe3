#pragma once
// Static figures of any CSV with a time column (a trajectory.csv, an exported
// runtime log): gnuplot draws the SVG, librsvg's rsvg-convert rasterises it
// to PNG. Shared by `cpdip plot` and `cpdip simulate --out`.

#include <string>
#include <vector>

#include "tools.hpp"  // ToolError

namespace cpdip::cli {

struct PlotRequest {
  std::string csv;                   ///< the input file
  std::string out;                   ///< FIG.svg or FIG.png
  std::vector<std::string> columns;  ///< empty: those of x, th1, th2, u the file has values for
  std::string x_column = "t";
  std::string title;  ///< empty: the file's name
  int width_px = 960;
};

struct PlotResult {
  std::string out;
  std::vector<std::string> columns;  ///< one curve each, in order
  std::vector<std::string> panels;   ///< one per unit, top to bottom
  std::size_t rows = 0;              ///< rows with every plotted column present
  std::size_t plotted = 0;           ///< rows after min/max decimation
};

/// Min/max buckets of a static figure: about one per pixel column.
inline constexpr std::size_t kPlotBuckets = 1000;

/// The unit of a column of trajectory.csv or of an exported log, by name
/// ("m", "rad", "V", "s", "us", ...); empty when the name does not say.
std::string ColumnUnit(const std::string& name);

/// Draws the columns against `x_column`, one panel per unit (the panels share
/// the time axis), one curve per column with a legend, the series decimated
/// by min/max over kPlotBuckets buckets (io/decimate.hpp). Rows where a
/// plotted cell is empty are left out. Throws InputError for a bad file,
/// column or output name, ToolError when gnuplot or rsvg-convert is missing
/// or fails.
PlotResult PlotCsv(const PlotRequest& request);

/// The basin of `cpdip roa --plane` as an SVG map: roa_plane.csv's columns 3
/// and 4 (the two axes, named `first` and `second`, rad or m, shown as given)
/// and 5 (caught: green, not: red), one square per run. Throws ToolError
/// when gnuplot is missing or fails, InputError when `out` cannot be written.
void PlotBasin(const std::string& csv, const std::string& out, const std::string& first,
               const std::string& second, const std::string& title);

}  // namespace cpdip::cli
