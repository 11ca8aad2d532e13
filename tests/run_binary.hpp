#pragma once
// Run the jamdem binary (JAMDEM_BINARY, set by CMake) with arguments and
// collect its exit status and its stdout and stderr together.
#include <sys/wait.h>

#include <cstdio>
#include <string>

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

}  // namespace jamdem::test
