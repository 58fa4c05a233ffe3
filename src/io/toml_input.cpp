#include "toml_input.hpp"

#include <fmt/format.h>

#include <fstream>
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

}  // namespace cpdip::io_detail
