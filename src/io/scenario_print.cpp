#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <optional>
#include <string>

#include "cpdip/io/scenario_file.hpp"
#include "scenario_schema.hpp"
#include "schema.hpp"
#include "toml_input.hpp"

// The scenario as a file: every key in the schema's order, commented with its
// unit, meaning and range when asked.

namespace cpdip {
namespace {

using V = ScenarioValue;
using Kind = ScenarioKind;
using io_detail::CommentBlock;
using io_detail::TomlFloat;

// the value's text; a number in a derived unit (degrees) gets the fewest
// digits that give back the same stored value
std::string ValueText(const ScenarioField& f, const Scenario& s, const V& value) {
  if (f.kind == Kind::kNumber && f.converted && f.set && std::isfinite(std::get<double>(value))) {
    const double v = std::get<double>(value);
    Scenario exact = s, copy = s;
    f.set(exact, V(v));
    for (int digits = 15; digits <= 17; ++digits) {
      const double shorter = std::strtod(fmt::format("{:.{}g}", v, digits).c_str(), nullptr);
      f.set(copy, V(shorter));
      if (f.get(copy) == f.get(exact)) return TomlFloat(shorter);
    }
  }
  return io_detail::ValueText(f.kind, value);
}

}  // namespace

std::string FormatScenario(const Scenario& s, bool commented) {
  std::string out;
  if (commented) {
    out +=
        "# cpdip scenario file: one simulated experiment (docs/scenario-files.md).\n"
        "# SI units unless a key's name says otherwise; every key is optional, an absent key\n"
        "# keeps the preset's value. State order [x, th1, th2, xd, th1d, th2d]; u = -K (x - "
        "x_ref).\n";
  }
  for (const ScenarioSection& section : ScenarioSections()) {
    if (!section.name.empty()) {
      out += "\n";
      if (commented) out += CommentBlock(section.meaning);
      out += fmt::format("[{}]\n", section.name);
    }
    for (const ScenarioField& f : ScenarioSchema()) {
      if (f.section != section.name) continue;
      const std::optional<V> value = f.get(s);
      if (commented) {
        std::string head = f.unit.empty() ? "" : fmt::format("[{}] ", f.unit);
        out += CommentBlock(fmt::format("{}{}; {}", head, f.meaning, DescribeScenarioRange(f)));
      }
      if (value) {
        out += fmt::format("{} = {}\n", f.key, ValueText(f, s, *value));
        continue;
      }
      if (!commented) continue;
      // absent: commented out, with the value it takes
      const std::optional<V> taken = f.effective ? f.effective(s) : std::nullopt;
      if (!taken) {
        out += fmt::format("# {} = ...  (absent: {})\n", f.key, f.unset);
        continue;
      }
      std::string text = ValueText(f, s, *taken);
      std::string lines;
      for (std::size_t start = 0; start < text.size();) {
        const std::size_t end = std::min(text.find('\n', start), text.size());
        lines += (lines.empty() ? "" : "\n# ") + text.substr(start, end - start);
        start = end + 1;
      }
      out += fmt::format("# {} = {}  (absent: {})\n", f.key, lines, f.unset);
    }
  }
  return out;
}

}  // namespace cpdip
