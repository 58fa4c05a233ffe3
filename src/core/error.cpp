#include "cpdip/core/error.hpp"

#include <fmt/format.h>

namespace cpdip {

std::string FormatNumber(double value) { return fmt::format("{}", value); }

}  // namespace cpdip
