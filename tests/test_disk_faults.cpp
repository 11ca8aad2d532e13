// A full disk or a read-only run directory: a clear error, the last
// checkpoint and the series up to it intact, and after making room a resume
// identical to a run that never failed. Uses a small tmpfs and a read-only
// bind mount (root, as CI is; skipped otherwise).
#include <gtest/gtest.h>
#include <sys/mount.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <fstream>

#include "src/checkpoint.hpp"
#include "src/series_writer.hpp"
#include "tests/run_binary.hpp"
#include "tests/support.hpp"

namespace jamdem::test {
namespace {

namespace fs = std::filesystem;

// Many rows (every_phi = 2e-5) so that the series outgrows a small disk.
const char* kCampaign = R"(
[scene]
particles = 300
seed = 9
[protocol]
mix_time = 10.0
prepare_rate = -1e-2
relax_time = 10.0
phi_start = 0.62
phi_end = 0.66
rate = -1e-3
[output]
every_phi = 2e-5
flush_every_s = 0.05
checkpoint_every_steps = 1000
)";

class DiskFaults : public ::testing::Test {
 protected:
  fs::path dir = fs::temp_directory_path() / ("jamdem-disk-" + std::to_string(::getpid()));
  fs::path disk = dir / "disk";
  fs::path profile = dir / "campaign.toml";
  bool mounted = false;
  void SetUp() override {
    fs::create_directories(disk);
    std::ofstream(profile) << kCampaign;
  }
  void TearDown() override {
    if (mounted) umount(disk.c_str());
    fs::remove_all(dir);
  }
  void mount_disk(const char* size) {
    if (mount("tmpfs", disk.c_str(), "tmpfs", 0, (std::string("size=") + size).c_str()) != 0)
      GTEST_SKIP() << "cannot mount a tmpfs here (needs root): " << std::strerror(errno);
    mounted = true;
  }
  void grow(const char* size) {
    ASSERT_EQ(mount("tmpfs", disk.c_str(), "tmpfs", MS_REMOUNT, (std::string("size=") + size).c_str()), 0)
        << std::strerror(errno);
  }
  std::string profile_text(const fs::path& run) {
    std::ifstream in(run / "profile.toml");
    return std::string(std::istreambuf_iterator<char>(in), {});
  }
  // After a failure: the newest checkpoint reads back, and the series holds
  // at least the rows it counts.
  void expect_intact(const fs::path& run) {
    const auto checkpoints = list_checkpoints(run);
    ASSERT_FALSE(checkpoints.empty());
    const State st = read_checkpoint(checkpoints.front(), profile_text(run));
    EXPECT_GE(SeriesWriter::counts_in((run / "series.h5").string()).rows, st.series.rows);
  }
};

TEST_F(DiskFaults, FullDiskIsReportedAndARunResumesIdenticallyAfterMakingRoom) {
  mount_disk("160k");
  if (IsSkipped()) return;  // GTEST_SKIP in mount_disk left only mount_disk
  const Result full = jamdem("run " + profile.string() + " --out " + (disk / "run").string());
  EXPECT_NE(full.status, 0);
  EXPECT_NE(full.output.find("disk full"), std::string::npos) << full.output;
  expect_intact(disk / "run");
  grow("16m");
  const Result resumed = jamdem("resume " + (disk / "run").string());
  ASSERT_EQ(resumed.status, 0) << resumed.output;
  ASSERT_EQ(jamdem("run " + profile.string() + " --out " + (dir / "reference").string()).status, 0);
  expect_identical_datasets(read_datasets(dir / "reference" / "series.h5"), read_datasets(disk / "run" / "series.h5"),
                          "after a full disk and a resume");
}

TEST_F(DiskFaults, ReadOnlyRunDirectoryIsAClearErrorAndTouchesNothing) {
  mount_disk("16m");
  if (IsSkipped()) return;
  ASSERT_EQ(jamdem("run " + profile.string() + " --set output.checkpoint_every_steps=0 --out " +
                   (disk / "run").string()).status, 0);
  // The same run seen through a read-only bind mount.
  const fs::path ro = dir / "read-only";
  fs::create_directories(ro);
  ASSERT_EQ(mount(disk.c_str(), ro.c_str(), nullptr, MS_BIND, nullptr), 0) << std::strerror(errno);
  ASSERT_EQ(mount(nullptr, ro.c_str(), nullptr, MS_REMOUNT | MS_BIND | MS_RDONLY, nullptr), 0) << std::strerror(errno);
  const auto before = read_datasets(disk / "run" / "series.h5");
  const Result resumed = jamdem("resume " + (ro / "run").string());
  const Result fresh = jamdem("run " + profile.string() + " --out " + (ro / "new").string());
  const Result overwrite = jamdem("run " + profile.string() + " --overwrite --out " + (ro / "run").string());
  umount(ro.c_str());
  for (const Result* r : {&resumed, &fresh, &overwrite}) {
    EXPECT_NE(r->status, 0) << r->output;
    EXPECT_NE(r->output.find("writable"), std::string::npos) << r->output;
  }
  expect_identical_datasets(before, read_datasets(disk / "run" / "series.h5"), "after the refused writes");
  expect_intact(disk / "run");
}

}  // namespace
}  // namespace jamdem::test
