#include "cpdip/io/csv_table.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <string_view>

#include "cpdip/core/error.hpp"

namespace cpdip {
namespace {

std::vector<std::string_view> Split(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    std::string_view field =
        line.substr(start, comma == std::string_view::npos ? line.npos : comma - start);
    while (!field.empty() && (field.front() == ' ' || field.front() == '\t'))
      field.remove_prefix(1);
    while (!field.empty() && (field.back() == ' ' || field.back() == '\t' || field.back() == '\r'))
      field.remove_suffix(1);
    out.push_back(field);
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return out;
}

bool Skip(std::string_view line) {
  const std::size_t first = line.find_first_not_of(" \t\r");
  return first == std::string_view::npos || line[first] == '#';
}

}  // namespace

CsvColumns ReadCsvColumns(const std::filesystem::path& path, std::span<const std::string> names,
                          bool allow_empty) {
  CsvColumns out;
  out.source = path.string();
  std::ifstream in(path);
  if (!in) throw InputError(fmt::format("{}: cannot open", out.source));
  std::string line;
  long line_no = 0;
  bool have_header = false;
  while (!have_header && std::getline(in, line)) {
    ++line_no;
    if (Skip(line)) continue;
    for (std::string_view f : Split(line)) out.header.emplace_back(f);
    have_header = true;
  }
  if (!have_header) throw InputError(fmt::format("{}: empty (expected a header line)", out.source));
  std::vector<std::size_t> index;
  for (const std::string& name : names) {
    std::size_t i = 0;
    while (i < out.header.size() && out.header[i] != name) ++i;
    if (i == out.header.size()) {
      throw InputError(fmt::format("{}: no column '{}' (the file has: {})", out.source, name,
                                   fmt::join(out.header, ", ")));
    }
    index.push_back(i);
    out.names.push_back(name);
  }
  out.values.resize(names.size());
  while (std::getline(in, line)) {
    ++line_no;
    if (Skip(line)) continue;
    const std::vector<std::string_view> fields = Split(line);
    if (fields.size() < out.header.size()) {
      throw InputError(fmt::format("{}:{}: {} fields, the header has {}", out.source, line_no,
                                   fields.size(), out.header.size()));
    }
    for (std::size_t c = 0; c < index.size(); ++c) {
      const std::string_view f = fields[index[c]];
      if (allow_empty && f.empty()) {
        out.values[c].push_back(std::numeric_limits<double>::quiet_NaN());
        continue;
      }
      double v = 0.0;
      const auto [end, ec] = std::from_chars(f.data(), f.data() + f.size(), v);
      if (ec != std::errc{} || end != f.data() + f.size() || !std::isfinite(v)) {
        throw InputError(fmt::format("{}:{}: column '{}': '{}' is not a finite number", out.source,
                                     line_no, out.names[c], f));
      }
      out.values[c].push_back(v);
    }
  }
  if (!in.eof()) throw InputError(fmt::format("{}: read error after line {}", out.source, line_no));
  return out;
}

}  // namespace cpdip
