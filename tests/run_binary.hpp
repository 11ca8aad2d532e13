#pragma once
// Run the jamdem binary (JAMDEM_BINARY, set by CMake) with arguments and
// collect its exit status and its stdout and stderr together.
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>

#include <cstdio>
#include <string>
#include <vector>

extern char** environ;

namespace jamdem::test {

struct Result {
  int status;
  std::string output;
};

// `environment`: assignments put before the command, e.g. "A=1 B=2".
inline Result jamdem_with_env(const std::string& environment, const std::string& args) {
  FILE* pipe = popen((environment + " " + std::string(JAMDEM_BINARY) + " " + args + " 2>&1").c_str(), "r");
  std::string out;
  char buf[4096];
  while (std::size_t n = fread(buf, 1, sizeof buf, pipe)) out.append(buf, n);
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

inline Result jamdem(const std::string& args) { return jamdem_with_env("", args); }

// Start `binary args...` without waiting for it (its stderr to /dev/null
// when `quiet`); the pid.
inline pid_t spawn(const char* binary, const std::vector<std::string>& args, bool quiet = false) {
  std::vector<std::string> all = {binary};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& s : all) argv.push_back(s.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  if (quiet) posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
  pid_t pid = -1;
  if (posix_spawn(&pid, binary, &actions, nullptr, argv.data(), environ) != 0) pid = -1;
  posix_spawn_file_actions_destroy(&actions);
  return pid;
}

// Its exit status, or 128 + the signal that ended it.
inline int wait_for_exit(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

}  // namespace jamdem::test
