#pragma once
/// @file
/// Numeric columns of a CSV file with a header line, read by name: what
/// `cpdip plot` reads from a trajectory.csv, an exported runtime log or any
/// file of the same shape. Fields are separated by commas; blank lines and
/// lines starting with `#` are skipped.

#include <filesystem>
#include <span>
#include <string>
#include <vector>

namespace cpdip {

struct CsvColumns {
  std::string source;                       ///< the file, for messages
  std::vector<std::string> header;          ///< every column of the file, in order
  std::vector<std::string> names;           ///< the columns read, in the order asked
  std::vector<std::vector<double>> values;  ///< values[c][row], finite (or NaN: allow_empty)
};

/// Reads the named columns. Throws InputError naming the file and, as the
/// case may be, the missing column (with the columns the file has), or the
/// line, column and text of a field that is not a finite number, or a row
/// with fewer fields than the header; also for an unreadable or empty file.
/// With `allow_empty`, an empty field reads as NaN (a cell the file leaves
/// blank, such as an exported log's true state of a network plant) instead.
CsvColumns ReadCsvColumns(const std::filesystem::path& path, std::span<const std::string> names,
                          bool allow_empty = false);

}  // namespace cpdip
