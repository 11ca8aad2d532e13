// The checkpoint format's promise (README, "Long campaigns"): the version 5
// checkpoint committed in tests/fixtures/checkpoint-v5/ (N = 20, written
// when the version was made) reads back with its known values, as one leg,
// and resumes bitwise under version 7; a checkpoint of a version this
// jamdem does not read is refused with a message that names its version and
// says what to do.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <array>
#include <fstream>
#include <sstream>

#include "src/checkpoint.hpp"
#include "src/h5.hpp"
#include "src/run.hpp"
#include "tests/support.hpp"

namespace jamdem::test {
namespace {

namespace fs = std::filesystem;

const fs::path kFixture = fs::path(JAMDEM_SOURCE_DIR) / "tests" / "fixtures" / "checkpoint-v5";
const fs::path kCheckpoint = kFixture / "checkpoint-000000030000.h5";

std::string read_file(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

class CheckpointFormat : public ::testing::Test {
 protected:
  fs::path dir = fs::temp_directory_path() / ("jamdem-format-" + std::to_string(::getpid()) + "-" +
                                              ::testing::UnitTest::GetInstance()->current_test_info()->name());
  void SetUp() override { fs::create_directories(dir); }
  void TearDown() override { fs::remove_all(dir); }
};

TEST_F(CheckpointFormat, TheVersion5FixtureReadsBackWithItsKnownValues) {
  const State st = read_checkpoint(kCheckpoint, read_file(kFixture / "profile.toml"));
  // Every scalar, the generator, and particle 7 (id order) of each array.
  EXPECT_EQ(st.particles.size(), 40u);
  EXPECT_EQ(st.phase, Phase::Compression);
  EXPECT_TRUE(st.series.has_previous);
  EXPECT_TRUE(st.events.jammed);
  EXPECT_FALSE(st.events.active);
  EXPECT_EQ(st.step, 30000);
  EXPECT_EQ(st.phase_start_step, 10893);
  EXPECT_EQ(st.phase_steps, 22000);
  EXPECT_EQ(st.series.rows, 43);
  EXPECT_EQ(st.events.baseline_rows, 24);
  EXPECT_EQ(st.events.events, 0);
  EXPECT_EQ(st.events.current.start_step, 29587);
  EXPECT_EQ(st.events.current.snapshot_before, -1);
  EXPECT_EQ(st.snapshots.count, 17);
  EXPECT_EQ(st.snapshots.previous_step, 28750);
  EXPECT_EQ(st.phase_start_box, 0x1.bc24e48e6d732p+2);  // 6.9397517577070165
  EXPECT_EQ(st.strain_rate, -0x1.0624dd2f1a9fcp-10);  // -0.001
  EXPECT_EQ(st.series.next_output_phi, 0x1.5f3b645a1cac0p-1);  // 0.6859999999999999
  EXPECT_EQ(st.series.previous_pressure, 0x1.157d4dd30168bp+10);  // 1109.9578750146636
  EXPECT_EQ(st.series.previous_box_length, 0x1.a92b4663f9269p+2);  // 6.643266294126627
  EXPECT_EQ(st.series.previous_energy_ratio, 0x1.3822a697711b8p-6);  // 0.019051230132178992
  EXPECT_EQ(st.events.log_baseline, 0x1.233d84e8d9318p+2);  // 4.5506298326406736
  EXPECT_EQ(st.events.current.phi_start, 0x1.5e357c7a80d53p-1);  // 0.684001817659388
  EXPECT_EQ(st.events.current.peak_energy_ratio, 0x0.0p+0);  // 0.0
  EXPECT_EQ(st.events.current.pressure_before, 0x1.157d4dd30168bp+10);  // 1109.9578750146636
  EXPECT_EQ(st.events.current.coordination_before, 0x1.d89d89d89d89ep+2);  // 7.384615384615385
  EXPECT_EQ(st.events.current.pressure_after, 0x0.0p+0);  // 0.0
  EXPECT_EQ(st.events.current.coordination_after, 0x0.0p+0);  // 0.0
  EXPECT_EQ(st.snapshots.next_phi, 0x1.5eb851eb851ebp-1);  // 0.6849999999999999
  EXPECT_EQ(st.rng.state(), (std::array<std::uint64_t, 4>{8794625271570126503ull, 16928581503849619444ull, 7513899157105371910ull, 17179972116006135116ull}));
  EXPECT_EQ(st.particles.sx[7], 0x1.8d6545a79585fp-5);
  EXPECT_EQ(st.particles.sy[7], 0x1.36ecafa4828c6p-3);
  EXPECT_EQ(st.particles.sz[7], 0x1.bd742732fd11bp-3);
  EXPECT_EQ(st.particles.dsx[7], 0x1.ea3f65b2cb030p-21);
  EXPECT_EQ(st.particles.dsy[7], -0x1.ac1ecb5e9e8bbp-17);
  EXPECT_EQ(st.particles.dsz[7], 0x1.c0613698575ccp-17);
  EXPECT_EQ(st.particles.diameter[7], 0x1.24ca99eb9cf52p+1);
  EXPECT_EQ(st.particles.inv_mass[7], 0x1.4ea57c7aabd6bp-14);
  EXPECT_EQ(st.events.reference.position[0][7], 0x1.95ca8532cfcedp-5);
  EXPECT_EQ(st.events.reference.velocity[2][7], 0x1.96e9e7993d99fp-6);
  EXPECT_EQ(st.snapshots.reference[1][7], 0x1.27338ad1240e8p-3);
  // Version 6's scalars: one leg, begun where the compression phase began.
  EXPECT_EQ(st.leg, 0);
  EXPECT_EQ(st.legs_start_step, st.phase_start_step);
  EXPECT_EQ(st.legs_start_box, st.phase_start_box);
  // Particle 6 has crossed the boundary on every axis.
  EXPECT_EQ(st.particles.imx[6], -1);
  EXPECT_EQ(st.particles.imy[6], 1);
  EXPECT_EQ(st.particles.imz[6], 1);
}

TEST_F(CheckpointFormat, TheVersion5FixtureResumesBitwise) {
  // The run the fixture was taken from, from the start, beside a copy whose
  // only checkpoint is the fixture: resumed, it must end on the same bits.
  const Profile profile = parse_profile(read_file(kFixture / "profile.toml"), "fixture profile.toml");
  start_run(profile, dir / "reference", false);
  fs::copy(dir / "reference", dir / "resumed", fs::copy_options::recursive);
  for (const fs::path& c : list_checkpoints(dir / "resumed")) fs::remove(c);
  fs::copy_file(kCheckpoint, dir / "resumed" / kCheckpoint.filename());
  // The run directory as the older jamdem left it: its profile.toml lacks
  // the keys added since (they take their defaults).
  fs::copy_file(kFixture / "profile.toml", dir / "resumed" / "profile.toml", fs::copy_options::overwrite_existing);
  resume_run(dir / "resumed");
  expect_identical_datasets(read_datasets(dir / "reference" / "series.h5"),
                            read_datasets(dir / "resumed" / "series.h5"), "the fixture resumed");
  const State a = read_checkpoint(list_checkpoints(dir / "reference").front(), profile.resolved);
  const fs::path last = list_checkpoints(dir / "resumed").front();
  const State b = read_checkpoint(last, checkpoint_profile(last));
  EXPECT_EQ(a.step, b.step);
  EXPECT_EQ(a.particles.sx, b.particles.sx);
  EXPECT_EQ(a.particles.dsx, b.particles.dsx);
  EXPECT_EQ(a.particles.imx, b.particles.imx);
}

TEST_F(CheckpointFormat, AnotherVersionIsRefusedWithItsVersionNamed) {
  // The fixture as format 4 wrote it: the version under its old name.
  const fs::path old = dir / kCheckpoint.filename();
  fs::copy_file(kCheckpoint, old);
  {
    h5::Handle file(H5Fopen(old.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose);
    ASSERT_GE(H5Adelete(file, "format_version"), 0);
    h5::write_attribute(file, "format", std::int64_t{4});
  }
  try {
    read_checkpoint(old, read_file(kFixture / "profile.toml"));
    FAIL() << "a format 4 checkpoint was read";
  } catch (const CheckpointError& e) {
    const std::string what = e.what();
    for (const char* needle : {"checkpoint format version 4", "this jamdem reads versions 5 to 7",
                               "finish the run with the jamdem that wrote it", "jamdem run --overwrite"})
      EXPECT_NE(what.find(needle), std::string::npos) << needle << " not in: " << what;
  }
}

// A stray file named like a checkpoint with a step beyond int64 is not
// listed (sorting the list threw std::out_of_range from std::stoll).
TEST_F(CheckpointFormat, ANameWithMoreDigitsThanAStepIsNoCheckpoint) {
  for (const char* name : {"checkpoint-000000000007.h5", "checkpoint-99999999999999999999.h5",
                           "checkpoint-000000000009.h5"})
    std::ofstream(dir / name) << "x";
  const std::vector<fs::path> listed = list_checkpoints(dir);
  ASSERT_EQ(listed.size(), 2u);
  EXPECT_EQ(listed[0].filename(), "checkpoint-000000000009.h5");
  EXPECT_EQ(listed[1].filename(), "checkpoint-000000000007.h5");
}

// What libFuzzer found in the reader (tests/fuzz/corpus/checkpoint/): each
// file is refused with a CheckpointError, as a resume passes over it. One
// declares chunks larger than it stores, which HDF5 1.10's H5Dread copied
// past its own buffer (the ASan leg would fail here without the layout check).
TEST_F(CheckpointFormat, WhatTheFuzzerFoundIsRefusedWithACheckpointError) {
  const fs::path corpus = fs::path(JAMDEM_SOURCE_DIR) / "tests" / "fuzz" / "corpus" / "checkpoint";
  int files = 0;
  for (const auto& entry : fs::directory_iterator(corpus)) {
    ++files;
    std::string why = "(read back)";
    try {
      read_checkpoint(entry.path(), checkpoint_origin(entry.path()).profile);
    } catch (const CheckpointError& e) {
      why = e.what();
    }
    EXPECT_NE(why, "(read back)") << entry.path();
    if (entry.path().filename().string().starts_with("crash-chunk")) {
      EXPECT_NE(why.find("is not laid out as jamdem writes it"), std::string::npos) << why;
    }
  }
  EXPECT_GE(files, 2);
}

}  // namespace
}  // namespace jamdem::test
