#pragma once
// One reader for every kind of cpdip file (a rig, a scenario, the kinds to
// come): the unknown keys and sections with a did-you-mean hint, the required
// ones, each key's value read as its FieldInfo (core/schema.hpp) says and
// checked against its range, and every problem as `FILE:LINE: KEY = VALUE:
// expected WHAT, got WHY`, sorted by line. The file kind's own reader walks
// its schema and sets its target. Private to the library.

#include <toml++/toml.h>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "cpdip/core/schema.hpp"

namespace cpdip::io_detail {

/// One table of a file kind ("" the root) and its keys.
struct SchemaSection {
  std::string_view name;
  std::string_view meaning;
  bool required = false;  ///< a file without it is refused
  std::vector<const FieldInfo*> fields;
};

class SchemaReader {
 public:
  SchemaReader(const toml::table& root, std::string_view source) : root_(root), source_(source) {}

  /// "FILE:LINE" of a place in the file, "FILE" when it has no line.
  std::string Where(const toml::source_region& region) const;
  std::string Where(const toml::node& node) const { return Where(node.source()); }
  /// A problem, "WHERE: WHAT".
  void Add(const std::string& where, std::string_view what);
  /// "WHERE: KEY = VALUE: expected WHAT[, got WHY]" at the node's line.
  void Fail(const toml::node& node, std::string_view key, std::string_view expected,
            std::string_view got = {});
  bool ok() const { return errors_.empty(); }
  /// InputError listing every problem, one per line, in the order of their lines.
  void Throw() const;

  /// Keys and sections the schema does not know, with a hint; named
  /// sections that are not tables.
  void CheckUnknown(std::span<const SchemaSection> sections);
  /// Required sections and keys the file does not have.
  void CheckRequired(std::span<const SchemaSection> sections);
  /// `key` of section `section` ("" the root); nullptr when absent or when
  /// the section is not a table.
  const toml::node* Node(std::string_view section, std::string_view key) const;
  /// The node as `field`'s kind, within its range; nullopt, the problem
  /// recorded under `key` (its name in messages, "cart.mass"), when not.
  std::optional<FieldValue> Read(const FieldInfo& field, std::string_view key,
                                 const toml::node& node);

 private:
  const toml::table& root_;
  std::string_view source_;
  std::vector<std::string> errors_;
};

/// InputError listing `errors` ("SOURCE:LINE: ..."), one per line, in the
/// order of their lines; nothing when there are none.
void ThrowSorted(std::vector<std::string> errors, std::string_view source);

/// A value as TOML text: the shortest float that reads back (TomlFloat), a
/// quoted string, an array (of strings, one per line).
std::string ValueText(FieldKind kind, const FieldValue& value);

}  // namespace cpdip::io_detail
