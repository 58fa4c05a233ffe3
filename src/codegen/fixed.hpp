#pragma once
// Internal to codegen/: the generated C's fixed parts (src/codegen/fixed.c,
// C that compiles on its own), copied in with the prefix and the
// arithmetic's zero put in.

#include <string>
#include <string_view>

namespace cpdip::codegen::detail {

/// The part `name` of fixed.c ("abs_finite", "position", "filter", "arm",
/// "trip_stop"): its text between "@part NAME" and "@end", with
/// CPDIP_GEN_ZERO as `zero`, then cpdip_gen as `prefix` and CPDIP_GEN as
/// `upper`.
std::string FixedC(std::string_view name, const std::string& prefix, const std::string& upper,
                   const std::string& zero);

/// fixed.c's bytes, embedded when CMake configures (cmake/embed.cmake).
std::string_view EmbeddedSource(std::string_view name);

}  // namespace cpdip::codegen::detail
