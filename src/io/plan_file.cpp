#include "cpdip/io/plan_file.hpp"

#include <fmt/format.h>

#include <fstream>

#include "cpdip/core/error.hpp"

namespace cpdip {

std::string_view PlanCsvHeader() { return "t,x,th1,th2,xd,th1d,th2d,u"; }

std::string FormatPlanCsv(const swingup::Plan& plan) {
  std::string out(PlanCsvHeader());
  out += '\n';
  out.reserve(out.size() + 170 * plan.t.size());
  auto it = std::back_inserter(out);
  for (std::size_t k = 0; k < plan.t.size(); ++k) {
    const State& x = plan.x[k];
    fmt::format_to(it, "{:.6f},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g}\n",
                   plan.t[k], x[0], x[1], x[2], x[3], x[4], x[5], plan.u[k]);
  }
  return out;
}

void WritePlanCsv(const std::filesystem::path& path, const swingup::Plan& plan) {
  std::ofstream f(path, std::ios::binary);
  f << FormatPlanCsv(plan);
  if (!f) throw InputError(fmt::format("{}: cannot write", path.string()));
}

}  // namespace cpdip
