#pragma once
/// @file
/// Rig files: TOML in, TOML out.
///
/// The keys, their meaning, unit and valid range come from RigSchema() (see
/// cpdip/model/rig.hpp); `cpdip params` prints the built-in rig with all of it
/// as comments. Every refusal is an InputError of the form
/// `FILE:LINE: KEY = VALUE: expected WHAT`, one line per problem.

#include <filesystem>
#include <string>
#include <string_view>

#include "cpdip/model/rig.hpp"

namespace cpdip {

/// Parses rig-file text. `source` names it in messages (a path, "<stdin>").
/// Refuses TOML syntax errors, unknown sections and keys, missing required
/// sections and keys, wrong types, non-finite and out-of-range values, and the
/// combinations Violations() refuses. Optional keys absent from the file take
/// DefaultRig()'s values (`assumptions` becomes empty).
Rig ParseRig(std::string_view text, std::string_view source);

/// Reads and parses a rig file; an unreadable file is an InputError too.
Rig LoadRigFile(const std::filesystem::path& path);

/// The rig as a TOML rig file that ParseRig() reads back to the same values.
/// With `commented`, each key is preceded by its symbol, unit, meaning and
/// valid range, so the text documents itself.
std::string FormatRig(const Rig& rig, bool commented = true);

}  // namespace cpdip
