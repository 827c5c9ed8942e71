#pragma once
// Running a command as a user would, for tests of the `pelton` command line: its exit code
// and everything it printed (stdout and stderr together).
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

namespace pelton_test {

struct CommandResult {
  int code = -1;    ///< exit code; -1 if the command could not run or was killed
  std::string out;  ///< stdout and stderr together
};

inline CommandResult run_shell(const std::string& command) {
  CommandResult r;
  FILE* p = ::popen((command + " 2>&1").c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), p)) r.out += buf.data();
  const int status = ::pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

/// The built pelton (PELTON_BINARY) with the in-tree plugins only.
inline CommandResult run_pelton(const std::string& args) {
  return run_shell(std::string("PELTON_PLUGIN_PATH= \"") + PELTON_BINARY + "\" " + args);
}

/// Starts `args` (argv[0] a path) as a child with the in-tree plugins only, for tests that
/// signal it; its stderr goes to `stderr_log` when given. Returns the child's pid.
inline pid_t spawn_process(const std::vector<std::string>& args, const char* stderr_log = nullptr) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    std::vector<char*> argv;
    for (const auto& s : args) argv.push_back(const_cast<char*>(s.c_str()));
    argv.push_back(nullptr);
    ::setenv("PELTON_PLUGIN_PATH", "", 1);
    if (stderr_log)
      if (FILE* f = std::freopen(stderr_log, "w", stderr)) (void)f;
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  return pid;
}

}  // namespace pelton_test
