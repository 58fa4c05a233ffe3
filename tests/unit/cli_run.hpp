#pragma once
// Runs the `cpdip` program as a user does, for the command-line tests.

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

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

}  // namespace cpdip::testing
