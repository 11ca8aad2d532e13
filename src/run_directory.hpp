#pragma once
// A run directory: RUN/profile.toml (the resolved profile), RUN/log.txt (the
// progress log), RUN/series.h5, RUN/checkpoint-*.h5, RUN/snapshots/ with
// RUN/snapshots.xdmf, RUN/status.toml and RUN/lock. Opening one takes the lock (one writer per directory) and never
// touches what is on disk until every check has passed.
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

namespace jamdem {

struct RunDirectoryError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class RunDirectory {
 public:
  enum class Mode { Create, Overwrite, Resume };
  // Create: RUN must be absent or empty. Overwrite: jamdem's own files in
  // RUN are replaced, nothing else. Resume: RUN must hold a run.
  RunDirectory(const std::filesystem::path& path, Mode mode);
  ~RunDirectory();
  RunDirectory(const RunDirectory&) = delete;
  RunDirectory& operator=(const RunDirectory&) = delete;

  const std::filesystem::path& path() const { return path_; }
  void write_profile(const std::string& resolved) const;
  std::string read_profile() const;
  // A line on stderr and in log.txt.
  void log(const std::string& line);

  // Is a process holding RUN's lock (a run or resume in progress)?
  static bool locked(const std::filesystem::path& path);

 private:
  void lock();
  std::filesystem::path path_;
  int lock_fd_ = -1;
  std::ofstream log_;
};

}  // namespace jamdem
