#pragma once
// Checkpoints: the complete State at a step boundary, in id order, one HDF5
// file per checkpoint (RUN/checkpoint-<step>.h5). Written to a temporary
// file, synced, atomically renamed, and the directory synced; the newest two
// are kept. Integrity: Fletcher32 on every dataset, and a hash of the whole
// content verified on load. Cells and neighbour lists are not stored: forces
// do not depend on when or how the list was built (kernels/neighbours.hpp),
// so rebuilding them on resume changes no bit.
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "src/state.hpp"

namespace jamdem {

struct CheckpointError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Write `st` as RUN/checkpoint-<step>.h5 and prune to the newest `keep`.
std::filesystem::path write_checkpoint(const std::filesystem::path& run, const State& st,
                                       const std::string& profile, int keep = 2);

// Read and verify one checkpoint (throws CheckpointError naming the problem).
State read_checkpoint(const std::filesystem::path& file, const std::string& profile);

// The resolved profile a checkpoint was written under.
std::string checkpoint_profile(const std::filesystem::path& file);

// That, the revision of the jamdem that wrote it and its content hash.
struct CheckpointOrigin {
  std::string profile, revision;
  std::int64_t content_hash = 0;
};
CheckpointOrigin checkpoint_origin(const std::filesystem::path& file);

// Checkpoints in RUN, newest first.
std::vector<std::filesystem::path> list_checkpoints(const std::filesystem::path& run);

// The newest checkpoint that reads back intact and `accept`s; each one passed
// over is reported with its reason. Empty when none qualifies.
struct Loaded {
  State state;
  std::filesystem::path file;
};
std::optional<Loaded> load_newest_checkpoint(const std::filesystem::path& run, const std::string& profile,
                                             const std::function<void(const std::string&)>& report,
                                             const std::function<std::string(const State&)>& accept);

}  // namespace jamdem
