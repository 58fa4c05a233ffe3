#pragma once
// Reading TOML input for the io loaders: the file's text, and the parse with
// syntax errors turned into InputError "FILE:LINE:COL: TOML syntax error: ...".
// Private to the library.

#include <toml++/toml.h>
#include <filesystem>
#include <string>
#include <string_view>

namespace cpdip::io_detail {

/// The whole file; InputError "PATH: cannot open the WHAT file" if unreadable.
std::string ReadText(const std::filesystem::path& path, std::string_view what);

toml::table ParseToml(std::string_view text, std::string_view source);

}  // namespace cpdip::io_detail
