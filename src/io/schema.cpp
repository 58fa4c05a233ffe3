#include "schema.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "cpdip/core/error.hpp"
#include "toml_input.hpp"

// GCC 12 misreads std::optional<std::variant<..., std::vector<...>>> returns
// as possibly uninitialised under -O2 -fsanitize (a false positive: GCC
// PR 107919); every such value here is built in place.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

namespace cpdip::io_detail {

std::string SchemaReader::Where(const toml::source_region& region) const {
  if (region.begin.line == 0) return std::string(source_);
  return fmt::format("{}:{}", source_, region.begin.line);
}

void SchemaReader::Add(const std::string& where, std::string_view what) {
  errors_.push_back(fmt::format("{}: {}", where, what));
}

void SchemaReader::Fail(const toml::node& node, std::string_view key, std::string_view expected,
                        std::string_view got) {
  Add(Where(node), fmt::format("{} = {}: expected {}{}{}", key, NodeText(node), expected,
                               got.empty() ? "" : ", got ", got));
}

void ThrowSorted(std::vector<std::string> errors, std::string_view source) {
  if (errors.empty()) return;
  SortByLine(errors, source);
  std::string message;
  for (const std::string& e : errors) message += (message.empty() ? "" : "\n") + e;
  throw InputError(message);
}

void SchemaReader::Throw() const { ThrowSorted(errors_, source_); }

void SchemaReader::CheckUnknown(std::span<const SchemaSection> sections) {
  const auto find = [&](std::string_view name) -> const SchemaSection* {
    for (const SchemaSection& s : sections) {
      if (s.name == name) return &s;
    }
    return nullptr;
  };
  const auto has = [](const SchemaSection& s, std::string_view key) {
    return std::any_of(s.fields.begin(), s.fields.end(),
                       [&](const FieldInfo* f) { return f->key == key; });
  };
  const SchemaSection* top = find("");
  std::vector<std::string> root_known;
  if (top) {
    for (const FieldInfo* f : top->fields) root_known.emplace_back(f->key);
  }
  for (const SchemaSection& s : sections) {
    if (!s.name.empty()) root_known.push_back(fmt::format("[{}]", s.name));
  }
  for (auto&& [key, node] : root_) {
    const std::string k(key.str());
    const SchemaSection* section = k.empty() ? nullptr : find(k);
    if (!section && !(top && has(*top, k))) {
      Add(Where(key.source()),
          fmt::format("unknown {} \"{}\": {}", node.is_table() ? "section" : "key", k,
                      Hint(node.is_table() ? "[" + k + "]" : k, root_known)));
      continue;
    }
    if (!section) continue;
    if (!node.is_table()) {
      Fail(node, k, fmt::format("a table [{}]", k), TypeName(node));
      continue;
    }
    std::vector<std::string> known;
    for (const FieldInfo* f : section->fields) known.emplace_back(f->key);
    for (auto&& [sub, subnode] : *node.as_table()) {
      if (!has(*section, sub.str())) {
        Add(Where(sub.source()),
            fmt::format("unknown key \"{}.{}\": {}", k, sub.str(), Hint(sub.str(), known)));
      }
    }
  }
}

void SchemaReader::CheckRequired(std::span<const SchemaSection> sections) {
  for (const SchemaSection& s : sections) {
    const toml::table* table = &root_;
    if (!s.name.empty()) {
      const toml::node* node = root_.get(s.name);
      if (!node) {
        if (s.required) {
          Add(std::string(source_), fmt::format("missing section [{}] ({})", s.name, s.meaning));
        }
        continue;
      }
      if (!node->is_table()) continue;  // (CheckUnknown's)
      table = node->as_table();
    }
    for (const FieldInfo* f : s.fields) {
      if (!f->required || table->get(f->key)) continue;
      const std::string key =
          s.name.empty() ? std::string(f->key) : fmt::format("{}.{}", s.name, f->key);
      Add(s.name.empty() ? std::string(source_) : Where(*table),
          fmt::format("missing key {}{}: {}, {}", key,
                      f->unit.empty() ? "" : fmt::format(" [{}]", f->unit), f->meaning,
                      DescribeRange(*f)));
    }
  }
}

const toml::node* SchemaReader::Node(std::string_view section, std::string_view key) const {
  if (section.empty()) return root_.get(key);
  const toml::node* t = root_.get(section);
  return t && t->is_table() ? t->as_table()->get(key) : nullptr;
}

std::optional<FieldValue> SchemaReader::Read(const FieldInfo& f, std::string_view key,
                                             const toml::node& n) {
  const auto number = [](const toml::node& e) -> std::optional<double> {
    if (const auto* d = e.as_floating_point()) return d->get();
    if (const auto* i = e.as_integer()) return static_cast<double>(i->get());
    return std::nullopt;
  };
  // why a number is not one of the field's
  const auto why = [&f](double v) -> std::string_view {
    if (std::isnan(v) || (std::isinf(v) && !f.allow_inf)) return "a non-finite number";
    return "a value out of range";
  };
  const std::string range = DescribeRange(f);
  switch (f.kind) {
    case FieldKind::kNumber: {
      const std::optional<double> v = number(n);
      if (!v) {
        Fail(n, key, range, TypeName(n));
        return std::nullopt;
      }
      if (!InRange(f, *v)) {
        Fail(n, key, range, why(*v));
        return std::nullopt;
      }
      return FieldValue(*v);
    }
    case FieldKind::kInteger: {
      const auto* i = n.as_integer();
      if (!i) {
        Fail(n, key, range, TypeName(n));
        return std::nullopt;
      }
      if (!InRange(f, static_cast<double>(i->get()))) {
        Fail(n, key, range, "a value out of range");
        return std::nullopt;
      }
      return FieldValue(static_cast<std::int64_t>(i->get()));
    }
    case FieldKind::kBoolean:
      if (!n.as_boolean()) {
        Fail(n, key, range, TypeName(n));
        return std::nullopt;
      }
      return FieldValue(n.as_boolean()->get());
    case FieldKind::kChoice:
    case FieldKind::kText: {
      const auto* s = n.as_string();
      if (!s) {
        Fail(n, key, range, TypeName(n));
        return std::nullopt;
      }
      if (f.kind == FieldKind::kText && s->get().empty()) {
        Fail(n, key, range, "an empty string");
        return std::nullopt;
      }
      if (f.kind == FieldKind::kChoice &&
          std::find(f.choices.begin(), f.choices.end(), s->get()) == f.choices.end()) {
        Fail(n, key, range, "another string");
        return std::nullopt;
      }
      return FieldValue(std::string(s->get()));
    }
    case FieldKind::kTextList: {
      const auto* a = n.as_array();
      if (!a) {
        Fail(n, key, range, TypeName(n));
        return std::nullopt;
      }
      std::vector<std::string> items;
      for (const toml::node& item : *a) {
        const auto* s = item.as_string();
        if (!s) {
          Add(Where(item), fmt::format("{}: item {} = {}: expected a string, got {}", key,
                                       items.size() + 1, NodeText(item), TypeName(item)));
          return std::nullopt;
        }
        items.push_back(s->get());
      }
      return FieldValue(std::move(items));
    }
    case FieldKind::kVector: {
      const auto* a = n.as_array();
      if (!a) {
        Fail(n, key, fmt::format("an array of {}", range), TypeName(n));
        return std::nullopt;
      }
      if (static_cast<int>(a->size()) != f.size) {
        Fail(n, key, fmt::format("an array of {}", range), fmt::format("{} items", a->size()));
        return std::nullopt;
      }
      std::vector<double> items;
      for (std::size_t i = 0; i < a->size(); ++i) {
        const std::optional<double> v = number(*a->get(i));
        if (!v) {
          Fail(n, key, fmt::format("an array of {} numbers (item {} is not one)", f.size, i + 1),
               TypeName(*a->get(i)));
          return std::nullopt;
        }
        if (!InRange(f, *v)) {
          Fail(n, key, fmt::format("{} (item {} is not)", range, i + 1), why(*v));
          return std::nullopt;
        }
        items.push_back(*v);
      }
      return FieldValue(std::move(items));
    }
  }
  return std::nullopt;
}

std::string ValueText(FieldKind kind, const FieldValue& value) {
  switch (kind) {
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
      std::string out = "[\n";
      for (const std::string& item : items) out += fmt::format("  {},\n", TomlString(item));
      return out + "]";
    }
    case FieldKind::kVector: {
      std::string out = "[";
      for (double v : std::get<std::vector<double>>(value)) {
        out += (out.size() > 1 ? ", " : "") + TomlFloat(v);
      }
      return out + "]";
    }
  }
  return "";
}

}  // namespace cpdip::io_detail
