#include "cpdip/io/rig_file.hpp"

#include <fmt/format.h>

#include <toml++/toml.h>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include "cpdip/core/error.hpp"
#include "toml_input.hpp"

namespace cpdip {
namespace {

// where a problem is: "rig.toml:7" or just "rig.toml"
std::string Where(std::string_view source, const toml::source_region& region) {
  if (region.begin.line == 0) return std::string(source);
  return fmt::format("{}:{}", source, region.begin.line);
}

using io_detail::CommentBlock;
using io_detail::Hint;
using io_detail::NodeText;
using io_detail::TomlFloat;
using io_detail::TomlString;
using io_detail::TypeName;

class RigReader {
 public:
  RigReader(const toml::table& root, std::string_view source) : root_(root), source_(source) {}

  Rig Read() {
    Rig rig = DefaultRig();
    rig.assumptions.clear();
    CheckUnknown();
    for (const SectionSpec& section : RigSchema()) ReadSection(section, rig);
    Throw();
    // combinations, with the line of the key that is at fault
    for (const RigViolation& v : Violations(rig)) {
      const toml::node* node = root_.at_path(v.key).node();
      Add(node ? Where(source_, node->source()) : std::string(source_),
          fmt::format("{} = {}: expected {}", v.key, v.value, v.expected));
    }
    Throw();
    return rig;
  }

 private:
  void Add(std::string where, std::string what) {
    errors_.push_back(fmt::format("{}: {}", where, what));
  }

  void Throw() {
    if (errors_.empty()) return;
    io_detail::SortByLine(errors_, source_);
    std::string message;
    for (const std::string& e : errors_) message += (message.empty() ? "" : "\n") + e;
    throw InputError(message);
  }

  // keys the schema does not know, at the root and in every section
  void CheckUnknown() {
    std::vector<std::string> root_known;
    for (const SectionSpec& s : RigSchema()) {
      if (s.name.empty()) {
        for (const FieldSpec& f : s.fields) root_known.emplace_back(f.key);
      } else {
        root_known.push_back(fmt::format("[{}]", s.name));
      }
    }
    for (auto&& [key, node] : root_) {
      const std::string_view k = key.str();
      const SectionSpec* section = FindSection(k);
      const bool root_field = FindField(RigSchema()[0], k) != nullptr;
      if (!section && !root_field) {
        Add(Where(source_, key.source()),
            fmt::format(
                "unknown {} \"{}\": {}", node.is_table() ? "section" : "key", k,
                Hint(node.is_table() ? fmt::format("[{}]", k) : std::string(k), root_known)));
        continue;
      }
      if (section && node.is_table()) {
        std::vector<std::string> known;
        for (const FieldSpec& f : section->fields) known.emplace_back(f.key);
        for (auto&& [sub, subnode] : *node.as_table()) {
          if (!FindField(*section, sub.str())) {
            Add(Where(source_, sub.source()),
                fmt::format("unknown key \"{}.{}\": {}", k, sub.str(), Hint(sub.str(), known)));
          }
        }
      }
    }
  }

  static const SectionSpec* FindSection(std::string_view name) {
    for (const SectionSpec& s : RigSchema()) {
      if (!s.name.empty() && s.name == name) return &s;
    }
    return nullptr;
  }

  static const FieldSpec* FindField(const SectionSpec& section, std::string_view key) {
    for (const FieldSpec& f : section.fields) {
      if (f.key == key) return &f;
    }
    return nullptr;
  }

  void ReadSection(const SectionSpec& section, Rig& rig) {
    const toml::table* table = &root_;
    std::string table_where = std::string(source_);
    if (!section.name.empty()) {
      const toml::node* node = root_.get(section.name);
      if (!node) {
        if (section.required) {
          Add(std::string(source_),
              fmt::format("missing section [{}] ({})", section.name, section.meaning));
        }
        return;
      }
      if (!node->is_table()) {
        Add(Where(source_, node->source()),
            fmt::format("{} = {}: expected a table [{}], got {}", section.name, NodeText(*node),
                        section.name, TypeName(*node)));
        return;
      }
      table = node->as_table();
      table_where = Where(source_, table->source());
    }
    for (const FieldSpec& field : section.fields) {
      const std::string key = QualifiedKey(section, field);
      const toml::node* node = table->get(field.key);
      if (!node) {
        if (field.required) {
          Add(table_where, fmt::format("missing key {}{}: {}, {}", key,
                                       field.unit.empty() ? "" : fmt::format(" [{}]", field.unit),
                                       field.meaning, DescribeRange(field)));
        }
        continue;
      }
      ReadField(field, key, *node, rig);
    }
  }

  void ReadField(const FieldSpec& field, const std::string& key, const toml::node& node, Rig& rig) {
    const std::string where = Where(source_, node.source());
    const auto wrong = [&](std::string_view why) {
      Add(where, fmt::format("{} = {}: expected {}, got {}", key, NodeText(node),
                             DescribeRange(field), why));
    };
    switch (field.kind) {
      case FieldKind::kNumber: {
        double v = 0.0;
        if (const auto* f = node.as_floating_point()) {
          v = f->get();
        } else if (const auto* i = node.as_integer()) {
          v = static_cast<double>(i->get());
        } else {
          wrong(TypeName(node));
          return;
        }
        const bool below = field.min_open ? !(v > field.min) : !(v >= field.min);
        if (!std::isfinite(v)) {
          wrong("a non-finite number");
          return;
        }
        if (below || v > field.max) {
          wrong("a value out of range");
          return;
        }
        field.set(rig, v);
        return;
      }
      case FieldKind::kInteger: {
        const auto* i = node.as_integer();
        if (!i) {
          wrong(TypeName(node));
          return;
        }
        const auto v = i->get();
        const bool below = field.min_open ? !(static_cast<double>(v) > field.min)
                                          : !(static_cast<double>(v) >= field.min);
        if (below || static_cast<double>(v) > field.max) {
          wrong("a value out of range");
          return;
        }
        field.set(rig, static_cast<std::int64_t>(v));
        return;
      }
      case FieldKind::kBoolean: {
        const auto* b = node.as_boolean();
        if (!b) {
          wrong(TypeName(node));
          return;
        }
        field.set(rig, b->get());
        return;
      }
      case FieldKind::kChoice: {
        const auto* s = node.as_string();
        if (!s) {
          wrong(TypeName(node));
          return;
        }
        if (std::find(field.choices.begin(), field.choices.end(), s->get()) ==
            field.choices.end()) {
          wrong("another string");
          return;
        }
        field.set(rig, s->get());
        return;
      }
      case FieldKind::kText: {
        const auto* s = node.as_string();
        if (!s) {
          wrong(TypeName(node));
          return;
        }
        if (s->get().empty()) {
          wrong("an empty string");
          return;
        }
        field.set(rig, s->get());
        return;
      }
      case FieldKind::kTextList: {
        const auto* a = node.as_array();
        if (!a) {
          wrong(TypeName(node));
          return;
        }
        std::vector<std::string> items;
        for (const toml::node& item : *a) {
          const auto* s = item.as_string();
          if (!s) {
            Add(Where(source_, item.source()),
                fmt::format("{}: item {} = {}: expected a string, got {}", key, items.size() + 1,
                            NodeText(item), TypeName(item)));
            return;
          }
          items.push_back(s->get());
        }
        field.set(rig, items);
        return;
      }
    }
  }

  const toml::table& root_;
  std::string_view source_;
  std::vector<std::string> errors_;
};

std::string ValueText(const FieldSpec& field, const FieldValue& value) {
  switch (field.kind) {
    case FieldKind::kNumber:
      return TomlFloat(std::get<double>(value));
    case FieldKind::kInteger:
      return fmt::format("{}", std::get<std::int64_t>(value));
    case FieldKind::kBoolean:
      return std::get<bool>(value) ? "true" : "false";
    case FieldKind::kChoice:
    case FieldKind::kText:
      return TomlString(std::get<std::string>(value));
    case FieldKind::kTextList: {
      const auto& items = std::get<std::vector<std::string>>(value);
      if (items.empty()) return "[]";
      std::string s = "[\n";
      for (const std::string& item : items) s += fmt::format("  {},\n", TomlString(item));
      return s + "]";
    }
  }
  return "";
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
  return RigReader(root, source).Read();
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
      out += fmt::format("{} = {}\n", field.key, ValueText(field, field.get(rig)));
    }
  }
  return out;
}

}  // namespace cpdip
