#pragma once
// Running the program's own sub-commands as child processes (sweep cells, the demo's steps).
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "synthrl/core/check.hpp"

extern char** environ;

namespace synthrl::app {
namespace fs = std::filesystem;

inline std::string self_exe() {
  std::error_code ec;
  const auto p = fs::read_symlink("/proc/self/exe", ec);
  if (ec) synthrl::fail<synthrl::IoError>("synthrl", "cannot find the program's own path");
  return p.string();
}

/// Starts `synthrl args...` with stdout appended to `log` and stderr too unless `keep_stderr`
/// (then the child's progress shows on ours); returns the pid.
inline pid_t spawn(const std::vector<std::string>& args, const fs::path& log,
                   bool keep_stderr = false) {
  const std::string exe = self_exe();
  std::vector<char*> argv;
  argv.push_back(const_cast<char*>(exe.c_str()));
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_APPEND,
                                   0644);
  if (!keep_stderr) posix_spawn_file_actions_adddup2(&fa, STDOUT_FILENO, STDERR_FILENO);
  pid_t pid = 0;
  // /proc/self/exe is resolved in the child, a copy of this process: it runs this very program
  // even if its file was replaced (rebuilt) meanwhile.
  const int rc = posix_spawn(&pid, "/proc/self/exe", &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) synthrl::fail<synthrl::IoError>("synthrl", "cannot start " + exe);
  return pid;
}

inline int wait_exit(pid_t pid) {
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return -1;
  }
  return WIFEXITED(status) ? WEXITSTATUS(status)
                           : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}

/// Runs `synthrl args...` to completion; a non-zero exit is an IoError naming the sub-command.
inline void run_step(const std::vector<std::string>& args, const fs::path& log,
                     bool keep_stderr = false) {
  {
    std::ofstream l(log, std::ios::app);
    l << "$ synthrl";
    for (const auto& a : args) l << ' ' << a;
    l << '\n';
  }
  const int rc = wait_exit(spawn(args, log, keep_stderr));
  if (rc != 0) {
    std::string what;  // the sub-command words, e.g. "train cql"
    int words = 0;
    for (const auto& a : args)
      if (a.rfind("--", 0) != 0 && words++ < 2) what += (what.empty() ? "" : " ") + a;
    synthrl::fail<synthrl::IoError>(
        "synthrl",
        "step `" + what + "` exited with " + std::to_string(rc) + " (see " + log.string() + ")");
  }
}

}  // namespace synthrl::app
