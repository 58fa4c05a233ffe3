#include "cpdip/io/rig_file.hpp"

#include <fmt/format.h>

#include <toml++/toml.h>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include "cpdip/core/error.hpp"
#include "schema.hpp"
#include "toml_input.hpp"

namespace cpdip {
namespace {

using io_detail::CommentBlock;
using io_detail::TomlFloat;
using io_detail::TomlString;

// the rig's schema as the one reader's sections
std::vector<io_detail::SchemaSection> Sections() {
  std::vector<io_detail::SchemaSection> out;
  for (const SectionSpec& s : RigSchema()) {
    io_detail::SchemaSection section{s.name, s.meaning, s.required, {}};
    for (const FieldSpec& f : s.fields) section.fields.push_back(&f);
    out.push_back(std::move(section));
  }
  return out;
}

Rig ReadRig(const toml::table& root, std::string_view source) {
  io_detail::SchemaReader r(root, source);
  Rig rig = DefaultRig();
  rig.assumptions.clear();
  const std::vector<io_detail::SchemaSection> sections = Sections();
  r.CheckUnknown(sections);
  r.CheckRequired(sections);
  for (const SectionSpec& section : RigSchema()) {
    for (const FieldSpec& field : section.fields) {
      const toml::node* node = r.Node(section.name, field.key);
      if (!node) continue;
      if (std::optional<FieldValue> v = r.Read(field, QualifiedKey(section, field), *node)) {
        field.set(rig, *v);
      }
    }
  }
  r.Throw();
  // combinations, with the line of the key that is at fault
  for (const RigViolation& v : Violations(rig)) {
    const toml::node* node = root.at_path(v.key).node();
    r.Add(node ? r.Where(*node) : std::string(source),
          fmt::format("{} = {}: expected {}", v.key, v.value, v.expected));
  }
  r.Throw();
  return rig;
}

}  // namespace

Rig ParseRig(std::string_view text, std::string_view source) {
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw InputError(fmt::format("{}:{}:{}: TOML syntax error: {}", source, e.source().begin.line,
                                 e.source().begin.column, e.description()));
  }
  io_detail::RefuseOtherKind(root, source, io_detail::FileKind::kRig);
  return ReadRig(root, source);
}

Rig LoadRigFile(const std::filesystem::path& path) {
  return ParseRig(io_detail::ReadText(path, "rig"), path.string());
}

std::string FormatRig(const Rig& rig, bool commented) {
  std::string out;
  if (commented) {
    out +=
        "# cpdip rig file: one physical cart-pole double inverted pendulum.\n"
        "# SI units throughout (kg, m, s, rad, N). Every key is required unless marked\n"
        "# optional. Conventions: x positive right; th1 from the upward vertical, th2\n"
        "# relative to link 1, both counter-clockwise positive (docs/CONVENTIONS.md).\n";
  }
  for (const SectionSpec& section : RigSchema()) {
    if (!section.name.empty()) {
      out += "\n";
      if (commented) out += CommentBlock(section.meaning);
      out += fmt::format("[{}]\n", section.name);
    }
    for (const FieldSpec& field : section.fields) {
      if (commented) {
        std::string head;
        if (!field.symbol.empty()) head += field.symbol;
        if (!field.unit.empty()) head += fmt::format("{}[{}]", head.empty() ? "" : " ", field.unit);
        out +=
            CommentBlock(fmt::format("{}{}{}; {}{}", head, head.empty() ? "" : ": ", field.meaning,
                                     DescribeRange(field), field.required ? "" : " (optional)"));
      }
      out += fmt::format("{} = {}\n", field.key, io_detail::ValueText(field.kind, field.get(rig)));
    }
  }
  return out;
}

}  // namespace cpdip
