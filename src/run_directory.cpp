#include "src/run_directory.hpp"

#include <iostream>
#include <system_error>

namespace jamdem {

namespace fs = std::filesystem;

RunDirectory::RunDirectory(const fs::path& path, bool overwrite) : path_(path) {
  std::error_code ec;
  if (fs::exists(path, ec)) {
    if (!fs::is_directory(path, ec))
      throw RunDirectoryError("'" + path.string() + "' exists and is not a directory; choose another --out");
    if (!fs::is_empty(path, ec) && !overwrite)
      throw RunDirectoryError("run directory '" + path.string() +
                              "' already holds files; pass --overwrite to replace its output, or choose "
                              "another --out (to continue a stopped run, use `jamdem resume`)");
    for (const char* name : kOwnFiles) fs::remove(path / name, ec);
  } else if (!fs::create_directories(path, ec)) {
    throw RunDirectoryError("cannot create run directory '" + path.string() + "': " + ec.message());
  }
  log_.open(path / "log.txt", std::ios::app);
  if (!log_) throw RunDirectoryError("cannot write '" + (path / "log.txt").string() + "': check permissions");
}

void RunDirectory::write_profile(const std::string& resolved) const {
  std::ofstream out(path_ / "profile.toml");
  out << "# The resolved profile of this run: every key, defaults filled in.\n" << resolved;
  if (!out) throw RunDirectoryError("cannot write '" + (path_ / "profile.toml").string() + "'");
}

void RunDirectory::log(const std::string& line) {
  std::cerr << line << '\n';
  log_ << line << '\n';
  log_.flush();
}

}  // namespace jamdem
