#pragma once
// A run directory: RUN/profile.toml (the resolved profile), RUN/log.txt (the
// progress log) and RUN/series.h5. Opening one never touches what is on disk
// until every check has passed.
#include <filesystem>
#include <fstream>
#include <string>

namespace jamdem {

struct RunDirectoryError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class RunDirectory {
 public:
  // Create RUN for a new run. An existing RUN holding files is refused
  // unless `overwrite`, which replaces jamdem's own files there and nothing else.
  RunDirectory(const std::filesystem::path& path, bool overwrite);

  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path file(const char* name) const { return path_ / name; }
  void write_profile(const std::string& resolved) const;
  // A line on stderr and in log.txt.
  void log(const std::string& line);

  static constexpr const char* kOwnFiles[] = {"profile.toml", "log.txt", "series.h5"};

 private:
  std::filesystem::path path_;
  std::ofstream log_;
};

}  // namespace jamdem
