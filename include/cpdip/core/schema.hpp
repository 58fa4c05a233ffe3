#pragma once
/// @file
/// What a key of a cpdip file holds and which values it takes: one
/// description for every kind of file (a rig, a scenario, and the kinds to
/// come), read by one reader (src/io/schema.hpp), described by one function
/// and printed by each file's printer.
///
/// A file kind's schema is a list of its keys, each a FieldInfo with the
/// accessors of its target type (model/rig.hpp's FieldSpec for a Rig,
/// io/scenario_file.hpp's ScenarioField for a Scenario).

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace cpdip {

/// The kinds of value a key holds.
enum class FieldKind {
  kNumber,    ///< a real in [min, max] (TOML float or integer); finite unless allow_inf
  kInteger,   ///< a whole number in [min, max]
  kBoolean,   ///< true or false
  kChoice,    ///< one string out of `choices`
  kText,      ///< a non-empty string
  kTextList,  ///< an array of strings
  kVector,    ///< an array of `size` numbers, each as a kNumber
};

/// A key's value in its file form.
using FieldValue = std::variant<double, std::int64_t, bool, std::string, std::vector<std::string>,
                                std::vector<double>>;

/// One key: its name, its meaning for humans and the values it takes.
struct FieldInfo {
  std::string_view key;      ///< the key inside its section, e.g. "mass"
  std::string_view symbol;   ///< the paper's symbol, e.g. "m0" (may be empty)
  std::string_view unit;     ///< as printed, e.g. "kg" (empty if none)
  std::string_view meaning;  ///< one line for humans
  FieldKind kind = FieldKind::kNumber;
  double min = 0.0, max = 0.0;  ///< kNumber, kInteger; every item of a kVector
  bool min_open = false;        ///< the lower bound itself is refused
  bool allow_inf = false;       ///< kNumber, kVector: +inf accepted (no limit, no weight)
  int size = 0;                 ///< kVector: the number of items
  bool required = true;         ///< a file without it is refused
  std::span<const std::string_view> choices = {};  ///< kChoice: the accepted strings
};

/// Human text for the values a key takes, e.g. "a finite number > 0 and <=
/// 1000 kg", "one of \"el\", \"bm\"", "6 numbers, each a number >= 0 (inf: none)".
std::string DescribeRange(const FieldInfo& field);

/// Whether `v` is within a kNumber's, kInteger's or kVector item's range
/// (never NaN; inf only with allow_inf).
bool InRange(const FieldInfo& field, double v);

}  // namespace cpdip
