// libFuzzer target: the checkpoint reader (src/checkpoint.hpp). The input's
// bytes are written as a checkpoint file and read back as a resume would:
// the origin (profile, revision, hash), then the State under the profile the
// file names. Whatever the bytes, each read returns or throws a
// CheckpointError; anything else is a bug. The seed corpus is the committed
// fixture (tests/fixtures/checkpoint-v5), so mutations start from a valid file.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "src/checkpoint.hpp"

namespace {

// One file per fuzzing process, rewritten for every input: in /dev/shm where
// there is one, so that no input waits on a disk; removed at exit.
const std::filesystem::path& scratch_file() {
  static const std::filesystem::path file = [] {
    const std::filesystem::path dir = std::filesystem::exists("/dev/shm") ? "/dev/shm" : std::filesystem::temp_directory_path();
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove(scratch_file(), ec);
    });
    return dir / ("jamdem-fuzz-checkpoint-" + std::to_string(::getpid()) + ".h5");
  }();
  return file;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::filesystem::path& file = scratch_file();
  std::FILE* f = std::fopen(file.c_str(), "wb");
  if (!f) return 0;
  const bool written = std::fwrite(data, 1, size, f) == size;
  if (std::fclose(f) != 0 || !written) return 0;
  try {
    const jamdem::CheckpointOrigin origin = jamdem::checkpoint_origin(file);
    (void)jamdem::read_checkpoint(file, origin.profile);
  } catch (const jamdem::CheckpointError&) {
  }
  return 0;
}
