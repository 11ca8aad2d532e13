// libFuzzer target: the profile parser with --set overrides (src/profile.hpp).
// An input is profile text, except its lines that begin with "--set ": each
// of those is one override (what follows the prefix, to the end of the line).
// Whatever the bytes, parse_profile accepts them or throws a ProfileError;
// anything else (another exception, a crash, a sanitizer report) is a bug.
// An accepted profile's resolved text, parsed again, must resolve to itself:
// that is what a run directory's profile.toml and a checkpoint hold.
#include <cstdint>
#include <cstdlib>
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

#include "src/profile.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  constexpr std::string_view kSet = "--set ";
  std::string text;
  std::vector<std::string> overrides;
  for (std::size_t at = 0; at < input.size();) {
    const std::size_t end = std::min(input.find('\n', at), input.size());
    const std::string_view line = input.substr(at, end - at);
    if (line.starts_with(kSet))
      overrides.emplace_back(line.substr(kSet.size()));
    else
      (text += line) += '\n';
    at = end + 1;
  }
  jamdem::Profile profile;
  try {
    profile = jamdem::parse_profile(text, "<fuzz>", overrides);
  } catch (const jamdem::ProfileError&) {
    return 0;
  }
  const jamdem::Profile again = jamdem::parse_profile(profile.resolved, "<resolved>");
  if (again.resolved != profile.resolved) {
    std::fprintf(stderr, "a resolved profile resolves to another:\n%s\n---\n%s\n", profile.resolved.c_str(),
                 again.resolved.c_str());
    std::abort();
  }
  return 0;
}
