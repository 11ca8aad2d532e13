#include "src/run_directory.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cstring>
#include <iostream>
#include <sstream>
#include <system_error>

#include "src/checkpoint.hpp"
#include "src/snapshots.hpp"

namespace jamdem {

namespace fs = std::filesystem;

namespace {

const char* const kOwnFiles[] = {"profile.toml", "log.txt",      "series.h5",
                                 "series-at-checkpoint.h5", "status.toml", "summary.toml"};
const char* const kProfile = "profile.toml";

}  // namespace

RunDirectory::RunDirectory(const fs::path& path, Mode mode) : path_(path) {
  std::error_code ec;
  const bool exists = fs::exists(path, ec);
  if (exists && !fs::is_directory(path, ec))
    throw RunDirectoryError("'" + path.string() + "' exists and is not a directory; choose another --out");
  if (mode == Mode::Resume) {
    if (!exists || !fs::exists(path / kProfile))
      throw RunDirectoryError("'" + path.string() + "' holds no run to resume (no profile.toml); start one with `jamdem run`");
    lock();
  } else if (exists && !fs::is_empty(path, ec)) {
    if (mode == Mode::Create)
      throw RunDirectoryError("run directory '" + path.string() +
                              "' already holds files; pass --overwrite to replace its output, choose another "
                              "--out, or continue a stopped run with `jamdem resume " + path.string() + "`");
    lock();
    for (const char* name : kOwnFiles) fs::remove(path / name, ec);
    for (const fs::path& c : list_checkpoints(path)) fs::remove(c, ec);
    SnapshotWriter::remove_all(path);
    fs::remove_all(path / "plots", ec);  // tools/plot.py's figures of the run replaced
  } else {
    if (!exists && !fs::create_directories(path, ec))
      throw RunDirectoryError("cannot create run directory '" + path.string() + "': " + ec.message() +
                              "; choose a writable --out");
    lock();
  }
  log_.open(path / "log.txt", std::ios::app);
  if (!log_) throw RunDirectoryError("cannot write '" + (path / "log.txt").string() + "': check permissions");
}

RunDirectory::~RunDirectory() {
  if (lock_fd_ >= 0) ::close(lock_fd_);  // releases the flock
}

// flock, not the file's existence, is the lock: the kernel releases it when
// the process dies however it dies, so a stale RUN/lock never blocks.
void RunDirectory::lock() {
  const fs::path file = path_ / "lock";
  lock_fd_ = ::open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (lock_fd_ < 0)
    throw RunDirectoryError("cannot create '" + file.string() + "': " + std::strerror(errno) +
                            "; is the run directory writable? Nothing in it was changed");
  if (::flock(lock_fd_, LOCK_EX | LOCK_NB) != 0) {
    char pid[32] = {0};
    (void)!::pread(lock_fd_, pid, sizeof pid - 1, 0);
    ::close(lock_fd_);
    lock_fd_ = -1;
    throw RunDirectoryError("another jamdem (pid " + std::string(pid) + ") is writing to '" + path_.string() +
                            "'; wait for it, or stop it (kill -TERM " + std::string(pid) +
                            " checkpoints and exits) and then `jamdem resume`");
  }
  const std::string pid = std::to_string(::getpid());
  (void)!::ftruncate(lock_fd_, 0);
  (void)!::pwrite(lock_fd_, pid.data(), pid.size(), 0);
}

bool RunDirectory::locked(const fs::path& path) {
  const int fd = ::open((path / "lock").c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  const bool held = ::flock(fd, LOCK_SH | LOCK_NB) != 0;
  ::close(fd);
  return held;
}

void RunDirectory::write_profile(const std::string& resolved) const {
  std::ofstream out(path_ / kProfile);
  out << resolved;
  if (!out) throw RunDirectoryError("cannot write '" + (path_ / kProfile).string() + "'");
}

std::string RunDirectory::read_profile() const {
  std::ifstream in(path_ / kProfile);
  std::stringstream s;
  s << in.rdbuf();
  if (!in) throw RunDirectoryError("cannot read '" + (path_ / kProfile).string() + "'");
  return s.str();
}

void RunDirectory::log(const std::string& line) {
  std::cerr << line << '\n';
  log_ << line << '\n';
  log_.flush();
}

}  // namespace jamdem
