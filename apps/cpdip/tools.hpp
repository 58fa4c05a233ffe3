#pragma once
// The outside programs a command runs (gnuplot and rsvg-convert for `plot`,
// a C compiler and qemu for `pil`): a temporary folder, a program run to its
// end with its output in a log, a program left running.

#include <sys/types.h>

#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace cpdip::cli {

/// An outside program the command needs is missing or failed (exit code 6).
class ToolError : public std::runtime_error {
 public:
  explicit ToolError(const std::string& message) : std::runtime_error(message) {}
};

/// A temporary folder (`cpdip-WHAT-XXXXXX` in the system's), removed with
/// everything in it when this goes, unless kept.
class TempDir {
 public:
  explicit TempDir(std::string_view what);
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  void Keep() { keep_ = true; }

 private:
  std::filesystem::path path_;
  bool keep_ = false;
};

/// The program `name` on PATH (or `name` itself when it holds a '/' and is
/// executable), or none.
std::optional<std::filesystem::path> FindProgram(const std::string& name);

/// Runs argv[0] (looked up on PATH) with stdout and stderr into `log`; the
/// exit status, or throws ToolError naming `package` when the program is
/// missing.
int RunTool(const std::vector<std::string>& argv, const std::filesystem::path& log,
            std::string_view package);

/// A program left running (stdout and stderr into a log), killed and reaped
/// when this goes.
class Process {
 public:
  Process(const std::vector<std::string>& argv, const std::filesystem::path& log);
  ~Process();
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;
  /// Its exit status once it has ended (128 + the signal when killed), or
  /// none while it runs.
  std::optional<int> Poll();
  /// Waits up to `timeout_s` for it to end: its status, or none.
  std::optional<int> Wait(double timeout_s);

 private:
  pid_t pid_ = -1;
  std::optional<int> status_;
};

/// The file's text (empty when it cannot be read).
std::string Slurp(const std::filesystem::path& p);

}  // namespace cpdip::cli
