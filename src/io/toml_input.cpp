#include "toml_input.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include "cpdip/core/error.hpp"

namespace cpdip::io_detail {

std::string ReadText(const std::filesystem::path& path, std::string_view what) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw InputError(fmt::format("{}: cannot open the {} file for reading", path.string(), what));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw InputError(fmt::format("{}: read error", path.string()));
  return text.str();
}

toml::table ParseToml(std::string_view text, std::string_view source) {
  try {
    return toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw InputError(fmt::format("{}:{}:{}: TOML syntax error: {}", source, e.source().begin.line,
                                 e.source().begin.column, e.description()));
  }
}

// the node's text as it would appear in a file, cut short for messages
std::string NodeText(const toml::node& node) {
  if (const auto* str = node.as_string()) return fmt::format("\"{}\"", str->get());
  std::ostringstream os;
  node.visit([&os](const auto& n) { os << n; });
  std::string s = os.str();
  std::replace(s.begin(), s.end(), '\n', ' ');
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return s;
}

std::string_view TypeName(const toml::node& node) {
  switch (node.type()) {
    case toml::node_type::table:
      return "a table";
    case toml::node_type::array:
      return "an array";
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a float";
    case toml::node_type::boolean:
      return "a boolean";
    case toml::node_type::date:
      return "a date";
    case toml::node_type::time:
      return "a time";
    case toml::node_type::date_time:
      return "a date-time";
    default:
      return "nothing";
  }
}

// Levenshtein distance, for "did you mean" hints on misspelt keys
namespace {
std::size_t EditDistance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

}  // namespace

void SortByLine(std::vector<std::string>& errors, std::string_view source) {
  const auto line = [&](const std::string& e) -> long {
    if (!e.starts_with(source) || e.size() <= source.size() || e[source.size()] != ':') return 0;
    long n = 0;
    std::size_t i = source.size() + 1;
    if (i >= e.size() || !std::isdigit(static_cast<unsigned char>(e[i]))) return 0;
    for (; i < e.size() && std::isdigit(static_cast<unsigned char>(e[i])); ++i) {
      n = n * 10 + (e[i] - '0');
      if (n > 100000000) break;
    }
    return n;
  };
  std::stable_sort(errors.begin(), errors.end(),
                   [&](const std::string& a, const std::string& b) { return line(a) < line(b); });
}

std::string Hint(std::string_view key, const std::vector<std::string>& known) {
  std::string best;
  std::size_t best_d = std::numeric_limits<std::size_t>::max();
  for (const std::string& k : known) {
    const std::size_t d = EditDistance(key, k);
    if (d < best_d) {
      best_d = d;
      best = k;
    }
  }
  // a key written without its unit's suffix, or with a wrong one
  // ("angle_window" for "angle_window_deg"): the known key it begins
  if (best_d > 2) {
    const auto word_prefix = [](std::string_view whole, std::string_view part) {
      return whole.size() > part.size() && whole.starts_with(part) && whole[part.size()] == '_';
    };
    for (const std::string& k : known) {
      const std::size_t cut = k.rfind('_');
      const std::string_view stem =
          cut == std::string::npos ? "" : std::string_view(k).substr(0, cut);
      if ((key.size() >= 4 && word_prefix(k, key)) ||
          (stem.find('_') != std::string_view::npos && word_prefix(key, stem))) {
        best = k;
        best_d = 0;
        break;
      }
    }
  }
  std::string list;
  for (const std::string& k : known) list += (list.empty() ? "" : ", ") + k;
  if (best_d <= 2) return fmt::format("did you mean \"{}\"? (known: {})", best, list);
  return fmt::format("known: {}", list);
}

std::string TomlString(const std::string& s) {
  std::ostringstream os;
  os << toml::value<std::string>(s);
  return os.str();
}

std::string TomlFloat(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  std::string s = fmt::format("{}", v);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

std::string CommentBlock(std::string_view text) {
  constexpr std::size_t kWidth = 88;
  std::string out, line = "#";
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find(' ', start);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view word = text.substr(start, end - start);
    if (line.size() > 2 && line.size() + 1 + word.size() > kWidth) {
      out += line + "\n";
      line = "#  ";
    }
    line += " ";
    line += word;
    start = end + 1;
  }
  return out + line + "\n";
}

}  // namespace cpdip::io_detail
