#include "cpdip/io/trajectory_file.hpp"

#include <fmt/format.h>

#include <fstream>

#include "cpdip/core/error.hpp"

namespace cpdip {

std::string_view TrajectoryCsvHeader() {
  return "t,x,th1,th2,xd,th1d,th2d,u,x_meas,th1_meas,th2_meas,x_est,th1_est,th2_est,xd_est,"
         "th1d_est,th2d_est";
}

std::string FormatTrajectoryCsv(std::span<const Sample> samples) {
  std::string out(TrajectoryCsvHeader());
  out += '\n';
  out.reserve(out.size() + 330 * samples.size());
  auto it = std::back_inserter(out);
  for (const Sample& p : samples) {
    fmt::format_to(it, "{:.6f},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g}", p.t,
                   p.x[0], p.x[1], p.x[2], p.x[3], p.x[4], p.x[5], p.u);
    for (int i = 0; i < 3; ++i) fmt::format_to(it, ",{:.17g}", p.measured[i]);
    for (int i = 0; i < 6; ++i) fmt::format_to(it, ",{:.17g}", p.estimated[i]);
    out += '\n';
  }
  return out;
}

void WriteTrajectoryCsv(const std::filesystem::path& path, std::span<const Sample> samples) {
  std::ofstream f(path, std::ios::binary);
  f << FormatTrajectoryCsv(samples);
  if (!f) throw InputError(fmt::format("{}: cannot write", path.string()));
}

}  // namespace cpdip
