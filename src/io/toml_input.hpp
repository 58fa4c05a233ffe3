#pragma once
// Reading TOML input for the io loaders: the file's text, and the parse with
// syntax errors turned into InputError "FILE:LINE:COL: TOML syntax error: ...".
// Private to the library.

#include <toml++/toml.h>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace cpdip::io_detail {

/// The whole file; InputError "PATH: cannot open the WHAT file" if unreadable.
std::string ReadText(const std::filesystem::path& path, std::string_view what);

toml::table ParseToml(std::string_view text, std::string_view source);

/// "did you mean \"K\"? (known: a, b, c)" when a known key is within two
/// edits of `key`, else "known: a, b, c".
std::string Hint(std::string_view key, const std::vector<std::string>& known);

/// The node's text as it would appear in a file, cut short for messages.
std::string NodeText(const toml::node& node);

/// "a table", "an integer", ... for messages.
std::string_view TypeName(const toml::node& node);

}  // namespace cpdip::io_detail
