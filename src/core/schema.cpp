#include "cpdip/core/schema.hpp"

#include <fmt/format.h>

#include <cmath>
#include <limits>

#include "cpdip/core/error.hpp"

namespace cpdip {

std::string DescribeRange(const FieldInfo& f) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const std::string unit = f.unit.empty() ? std::string() : fmt::format(" {}", f.unit);
  switch (f.kind) {
    case FieldKind::kNumber:
    case FieldKind::kInteger:
    case FieldKind::kVector: {
      std::string what = f.kind == FieldKind::kInteger ? "a whole number"
                         : f.allow_inf                 ? "a number"
                                                       : "a finite number";
      if (f.min > -kInf) {
        what += fmt::format(" {} {}", f.min_open ? ">" : ">=", FormatNumber(f.min));
      }
      if (f.max < kInf) what += fmt::format(" and <= {}", FormatNumber(f.max));
      if (f.kind != FieldKind::kVector) what += unit;
      if (f.allow_inf && f.max == kInf) what += " (inf: none)";
      if (f.kind == FieldKind::kVector) return fmt::format("{} numbers, each {}", f.size, what);
      return what;
    }
    case FieldKind::kBoolean:
      return "true or false";
    case FieldKind::kChoice: {
      std::string s = "one of";
      for (std::size_t i = 0; i < f.choices.size(); ++i) {
        s += fmt::format("{} \"{}\"", i == 0 ? "" : ",", f.choices[i]);
      }
      return s;
    }
    case FieldKind::kText:
      return "a non-empty string";
    case FieldKind::kTextList:
      return "an array of strings";
  }
  return "";
}

bool InRange(const FieldInfo& f, double v) {
  if (std::isnan(v)) return false;
  if (std::isinf(v) && !f.allow_inf) return false;
  const bool below = f.min_open ? !(v > f.min) : !(v >= f.min);
  return !below && v <= f.max;
}

}  // namespace cpdip
