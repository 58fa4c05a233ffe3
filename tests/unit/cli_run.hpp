#pragma once
// Runs the `cpdip` program as a user does, for the command-line tests.

#include <fcntl.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <utility>

namespace cpdip::testing {

struct Result {
  int code = -1;
  std::string out, err;
};

inline std::string Slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// `cpdip ARGS` through the shell (so ARGS may quote), stdin closed; `env`
/// goes before the program ("PATH=/nonexistent" runs it without gnuplot).
inline Result RunCli(const std::string& args, const std::string& env = "") {
  const auto dir = std::filesystem::temp_directory_path();
  const auto out = dir / ("cpdip_cli_out_" + std::to_string(::getpid()));
  const auto err = dir / ("cpdip_cli_err_" + std::to_string(::getpid()));
  const std::string cmd = (env.empty() ? "" : "env " + env + " ") + std::string(CPDIP_CLI_PATH) +
                          " " + args + " >" + out.string() + " 2>" + err.string() + " </dev/null";
  const int status = std::system(cmd.c_str());
  Result r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : 128;
  r.out = Slurp(out);
  r.err = Slurp(err);
  std::filesystem::remove(out);
  std::filesystem::remove(err);
  return r;
}

/// RunCli for a deterministic command several tests read (`reproduce`,
/// 20 s under the sanitizers): the first test process to ask runs it, the
/// others read its output from a cache keyed by the arguments and the
/// program's modification time and size (so a rebuilt cpdip runs again).
/// A lock per entry makes the tests that ask at once (ctest -j starts the
/// longest first) wait for the one that runs it instead of each running it.
inline Result RunCliCached(const std::string& args) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const auto stamp = fs::last_write_time(CPDIP_CLI_PATH, ec).time_since_epoch().count();
  const auto size = fs::file_size(CPDIP_CLI_PATH, ec);
  const std::string key = std::to_string(std::hash<std::string>{}(
      args + "|" + std::to_string(stamp) + "|" + std::to_string(size) + "|" + CPDIP_CLI_PATH));
  const fs::path dir = fs::temp_directory_path() / "cpdip_cli_cache";
  fs::create_directories(dir, ec);
  const fs::path out = dir / (key + ".out"), err = dir / (key + ".err"),
                 code = dir / (key + ".code");
  struct Lock {
    int fd;
    explicit Lock(const fs::path& p) : fd(::open(p.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644)) {
      if (fd >= 0) ::flock(fd, LOCK_EX);  // without a lock it still works, only slower
    }
    ~Lock() {
      if (fd >= 0) ::close(fd);  // closing releases the lock
    }
    Lock(const Lock&) = delete;
    Lock& operator=(const Lock&) = delete;
  } lock(dir / (key + ".lock"));
  if (fs::exists(code)) {
    Result r;
    r.code = std::stoi(Slurp(code));
    r.out = Slurp(out);
    r.err = Slurp(err);
    return r;
  }
  Result r = RunCli(args);
  // each file written beside and renamed into place: a reader never sees half
  const std::string tag = "." + std::to_string(::getpid());
  for (const auto& [path, text] : {std::pair{out, r.out}, std::pair{err, r.err}}) {
    std::ofstream(path.string() + tag) << text;
    fs::rename(path.string() + tag, path, ec);
  }
  std::ofstream(code.string() + tag) << r.code;
  fs::rename(code.string() + tag, code, ec);  // last: the entry is complete
  return r;
}

}  // namespace cpdip::testing
