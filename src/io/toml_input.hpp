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

/// A TOML string literal for `s` (quoted and escaped as toml++ writes it).
std::string TomlString(const std::string& s);

/// A TOML float: the shortest text that reads back to the same double, never
/// an integer literal; inf as inf.
std::string TomlFloat(double v);

/// Errors that begin "SOURCE:LINE:" in the order of their lines (a stable
/// sort; those without a line keep their place before the others).
void SortByLine(std::vector<std::string>& errors, std::string_view source);

/// The file kinds a reader expects.
enum class FileKind { kRig, kScenario };
/// Refuses, with one InputError saying what the file looks like and where it
/// goes, a file of the other kind: a rig file (its [cart], [link1], ...
/// sections, gravity) read as a scenario, or a scenario ([controller],
/// preset, duration, ...) read as a rig; a file with marks of both kinds is
/// left to the reader's own messages. (scenario_file.cpp: it knows both
/// schemas.)
void RefuseOtherKind(const toml::table& root, std::string_view source, FileKind reading);

/// "# " + text, wrapped at word boundaries to lines of at most 88 characters
/// (continuation lines indented), for the commented printers.
std::string CommentBlock(std::string_view text);

}  // namespace cpdip::io_detail
