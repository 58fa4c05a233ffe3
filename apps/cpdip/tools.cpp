#include "tools.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <thread>

#include "cpdip/core/error.hpp"

extern char** environ;

namespace cpdip::cli {

namespace fs = std::filesystem;

TempDir::TempDir(std::string_view what) {
  std::string pattern = (fs::temp_directory_path() / fmt::format("cpdip-{}-XXXXXX", what)).string();
  if (mkdtemp(pattern.data()) == nullptr) {
    throw InputError(
        fmt::format("cannot create a temporary folder in {}", fs::temp_directory_path().string()));
  }
  path_ = pattern;
}

TempDir::~TempDir() {
  if (keep_) return;
  std::error_code ec;
  fs::remove_all(path_, ec);
}

std::optional<fs::path> FindProgram(const std::string& name) {
  const auto runnable = [](const fs::path& p) {
    struct stat st {};
    return stat(p.c_str(), &st) == 0 && S_ISREG(st.st_mode) && access(p.c_str(), X_OK) == 0;
  };
  if (name.find('/') != std::string::npos) {
    if (runnable(name)) return fs::path(name);
    return std::nullopt;
  }
  const char* path = std::getenv("PATH");
  std::string_view dirs = path != nullptr ? path : "/usr/local/bin:/usr/bin:/bin";
  while (!dirs.empty()) {
    const std::size_t colon = dirs.find(':');
    const std::string_view dir = dirs.substr(0, colon);
    const fs::path candidate = fs::path(dir.empty() ? "." : std::string(dir)) / name;
    if (runnable(candidate)) return candidate;
    if (colon == std::string_view::npos) break;
    dirs.remove_prefix(colon + 1);
  }
  return std::nullopt;
}

namespace {

// argv[0] spawned with stdout and stderr into `log`: its pid, or -1 when it
// could not be started
pid_t Spawn(const std::vector<std::string>& argv, const fs::path& log) {
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  return rc == 0 ? pid : -1;
}

int StatusOf(int status) {
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

}  // namespace

int RunTool(const std::vector<std::string>& argv, const fs::path& log, std::string_view package) {
  const pid_t pid = Spawn(argv, log);
  if (pid < 0) {
    throw ToolError(fmt::format("{} is needed and was not found (Debian: apt-get install {})",
                                argv[0], package));
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) throw ToolError(fmt::format("{}: cannot wait for it", argv[0]));
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 127) {
    throw ToolError(fmt::format("{} is needed and was not found (Debian: apt-get install {})",
                                argv[0], package));
  }
  return StatusOf(status);
}

Process::Process(const std::vector<std::string>& argv, const fs::path& log)
    : pid_(Spawn(argv, log)) {
  if (pid_ < 0) throw ToolError(fmt::format("{}: could not be started", argv[0]));
}

Process::~Process() {
  if (!Poll()) {
    kill(pid_, SIGKILL);
    int status = 0;
    while (waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
    }
  }
}

std::optional<int> Process::Poll() {
  if (status_) return status_;
  int status = 0;
  const pid_t r = waitpid(pid_, &status, WNOHANG);
  if (r == pid_) status_ = StatusOf(status);
  return status_;
}

std::optional<int> Process::Wait(double timeout_s) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (!Poll()) {
    if (std::chrono::steady_clock::now() >= until) return std::nullopt;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return status_;
}

std::string Slurp(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace cpdip::cli
