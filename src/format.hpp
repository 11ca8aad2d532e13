#pragma once
// printf into a std::string, for log lines.
#include <cstdio>
#include <string>

namespace jamdem {

template <class... Args>
std::string format(const char* fmt, Args... args) {
  char buf[512];
  std::snprintf(buf, sizeof buf, fmt, args...);
  return buf;
}

}  // namespace jamdem
