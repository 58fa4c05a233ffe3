#include "fixed.hpp"

#include <fmt/format.h>

#include <stdexcept>

namespace cpdip::codegen::detail {

namespace {

// the names in one pass, left to right, the longest at a place first (what
// is put in is never searched again: a prefix may hold any of the names)
std::string PutIn(std::string_view s, const std::string& prefix, const std::string& upper,
                  const std::string& zero) {
  struct Name {
    std::string_view from;
    const std::string& to;
  };
  const Name names[] = {{"CPDIP_GEN_ZERO", zero}, {"cpdip_gen", prefix}, {"CPDIP_GEN", upper}};
  std::string out;
  for (std::size_t at = 0; at < s.size();) {
    const Name* hit = nullptr;
    for (const Name& n : names) {
      if (s.substr(at, n.from.size()) == n.from) {
        hit = &n;
        break;
      }
    }
    if (hit) {
      out += hit->to;
      at += hit->from.size();
    } else {
      out += s[at++];
    }
  }
  return out;
}

}  // namespace

std::string FixedC(std::string_view name, const std::string& prefix, const std::string& upper,
                   const std::string& zero) {
  const std::string_view source = EmbeddedSource("fixed_c");
  const std::string begin = fmt::format("/* @part {} */\n", name);
  const std::size_t from = source.find(begin);
  const std::size_t to = from == std::string_view::npos
                             ? std::string_view::npos
                             : source.find("/* @end */\n", from + begin.size());
  if (to == std::string_view::npos) {
    // the build embeds the file it compiles: a missing part is the code's bug
    throw std::logic_error(fmt::format("src/codegen/fixed.c has no part \"{}\"", name));
  }
  const std::string_view part = source.substr(from + begin.size(), to - from - begin.size());
  return PutIn(part, prefix, upper, zero);
}

}  // namespace cpdip::codegen::detail
