#include "cli_util.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <iostream>

#include "cpdip/core/error.hpp"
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

}  // namespace cpdip::cli
