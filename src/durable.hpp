#pragma once
// Files that survive a crash: written under a temporary name, synced, then
// renamed over the final name, and the directory synced, so a reader sees the
// old file or the new one, never half of one.
#include <filesystem>
#include <stdexcept>

namespace jamdem {

// fsync a file, or a directory; throws std::runtime_error naming the path.
void sync_path(const std::filesystem::path& path, bool directory = false);

// Sync `tmp`, rename it to `final_path` and sync their directory.
void publish(const std::filesystem::path& tmp, const std::filesystem::path& final_path);

}  // namespace jamdem
