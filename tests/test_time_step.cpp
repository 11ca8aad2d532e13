// The time step. numerics.prepare_dt_over_tc: the preparation runs at its
// own dt, so that runs which differ only in the compression's dt start it
// from the same state (the speed-accuracy ensembles compare just the
// compression), and the change of dt at the phase boundary survives a
// resume bit for bit. And a dt beyond what the speed-accuracy ensembles
// found accurate runs with a warning, in the log and the attributes.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstring>

#include <hdf5.h>

#include <fstream>

#include "src/checkpoint.hpp"
#include "src/h5.hpp"
#include "src/material.hpp"
#include "src/phase_plan.hpp"
#include "src/run.hpp"
#include "tests/support.hpp"

namespace jamdem::test {
namespace {

namespace fs = std::filesystem;

// A short preparation and a compression shorter than it, so that with
// checkpoint_every_steps = the preparation's length the two checkpoints
// kept are the one at the phase boundary and the final one.
const char* kProfile = R"(
[scene]
particles = 300
seed = 7
[protocol]
mix_time = 20.0
prepare_rate = -1e-2
relax_time = 20.0
phi_start = 0.63
phi_end = 0.6312
rate = -3e-4
[numerics]
prepare_dt_over_tc = 0.02
[output]
every_phi = 1e-4
)";

Profile profile_with(double dt_over_tc, std::int64_t checkpoint_every = 0) {
  return parse_profile(kProfile, "<prepare-dt test>",
                       {"numerics.dt_over_tc=" + std::to_string(dt_over_tc),
                        "output.checkpoint_every_steps=" + std::to_string(checkpoint_every)});
}

std::int64_t preparation_steps(const Profile& p) {
  std::int64_t steps = 0;
  for (const PhasePlan& ph : phase_plan(p))
    if (ph.phase != Phase::Compression) steps += ph.steps;
  return steps;
}

struct PrepareDt : ::testing::Test {
  fs::path dir = fs::temp_directory_path() / ("jamdem-prepare-dt-" + std::to_string(::getpid()));
  void SetUp() override { fs::create_directories(dir); }
  void TearDown() override { fs::remove_all(dir); }

  // Run `p` into dir/name; return its checkpoint at the phase boundary.
  State boundary_state(const Profile& p, const std::string& name) {
    start_run(p, dir / name, false);
    const std::vector<fs::path> kept = list_checkpoints(dir / name);
    EXPECT_EQ(kept.size(), 2u);
    const State st = read_checkpoint(kept.back(), p.resolved);
    EXPECT_EQ(st.step, preparation_steps(p));
    return st;
  }
};

TEST_F(PrepareDt, RunsThatDifferOnlyInDtStartTheirCompressionFromTheSameState) {
  const Profile fine = profile_with(0.02), coarse = profile_with(0.05);
  ASSERT_EQ(preparation_steps(fine), preparation_steps(coarse));
  const std::int64_t boundary = preparation_steps(fine);
  ASSERT_LT(phase_plan(fine)[3].steps, boundary) << "the compression must be shorter than the preparation";
  const Profile fine_run = profile_with(0.02, boundary), coarse_run = profile_with(0.05, boundary);
  const State a = boundary_state(fine_run, "fine");
  const State b = boundary_state(coarse_run, "coarse");
  ASSERT_EQ(a.phase, Phase::Relax);
  for (std::size_t i = 0; i < a.particles.size(); ++i) {
    ASSERT_EQ(a.particles.sx[i], b.particles.sx[i]) << "particle " << i;
    ASSERT_EQ(a.particles.dsz[i], b.particles.dsz[i]) << "particle " << i;
  }
  // ... and then the compressions differ (the test could fail).
  const State fa = read_checkpoint(list_checkpoints(dir / "fine").front(), fine_run.resolved);
  const State fb = read_checkpoint(list_checkpoints(dir / "coarse").front(), coarse_run.resolved);
  ASSERT_EQ(fa.phase, Phase::Done);
  EXPECT_NE(fa.particles.sx, fb.particles.sx);
  EXPECT_NE(fa.step, fb.step);
}

TEST_F(PrepareDt, TimeAndBoxContinueAcrossTheChangeOfDt) {
  const Profile p = profile_with(0.05);
  start_run(p, dir / "run", false);
  const auto series = read_datasets(dir / "run" / "series.h5");
  const auto column = [&](const std::string& name) {
    const std::vector<char>& raw = series.at(name);
    std::vector<double> v(raw.size() / sizeof(double));
    std::memcpy(v.data(), raw.data(), raw.size());
    return v;
  };
  const std::vector<double> time = column("time"), phi = column("phi");
  const std::vector<char>& raw_steps = series.at("step");
  std::vector<std::int64_t> step(raw_steps.size() / sizeof(std::int64_t));
  std::memcpy(step.data(), raw_steps.data(), raw_steps.size());
  const std::int64_t boundary = preparation_steps(p);
  ASSERT_EQ(step.front(), boundary);
  EXPECT_DOUBLE_EQ(time.front(), static_cast<double>(boundary) * p.prepare_dt());
  EXPECT_DOUBLE_EQ(time.back(), time.front() + static_cast<double>(step.back() - boundary) * p.dt());
  // phi(t) = phi(t_0) exp(-edot_v (t - t_0)) over the compression, which
  // runs at its own dt (the fast compression overshoots phi_start by a step)
  EXPECT_NEAR(phi.front(), p.protocol.phi_start, 1e-4);
  EXPECT_NEAR(phi.back(), phi.front() * std::exp(-p.protocol.rate * (time.back() - time.front())), 1e-12);
}

TEST_F(PrepareDt, AResumeAtThePhaseBoundaryIsBitwiseTheRunThatNeverStopped) {
  const Profile p = profile_with(0.05, preparation_steps(profile_with(0.05)));
  start_run(p, dir / "whole", false);
  fs::copy(dir / "whole", dir / "resumed");
  const std::vector<fs::path> kept = list_checkpoints(dir / "resumed");
  ASSERT_EQ(kept.size(), 2u);
  fs::remove(kept.front());  // back to the boundary, before the dt changed
  resume_run(dir / "resumed");
  expect_identical_datasets(read_datasets(dir / "whole" / "series.h5"), read_datasets(dir / "resumed" / "series.h5"),
                            "series");
  const State a = read_checkpoint(list_checkpoints(dir / "whole").front(), p.resolved);
  const State b = read_checkpoint(list_checkpoints(dir / "resumed").front(), p.resolved);
  ASSERT_EQ(a.step, b.step);
  for (std::size_t i = 0; i < a.particles.size(); ++i) {
    ASSERT_EQ(a.particles.sx[i], b.particles.sx[i]) << "particle " << i;
    ASSERT_EQ(a.particles.dsx[i], b.particles.dsx[i]) << "particle " << i;
  }
}

std::string dt_accuracy_of(const fs::path& run) {
  h5::Handle file(H5Fopen((run / "series.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  h5::Handle attr(H5Aopen(file, "dt_accuracy", H5P_DEFAULT), H5Aclose);
  h5::Handle type(H5Aget_type(attr), H5Tclose);
  std::string text(H5Tget_size(type), '\0');
  H5Aread(attr, type, text.data());
  return text;
}

TEST_F(PrepareDt, ADtBeyondTheAccurateRangeRunsWithAWarning) {
  start_run(profile_with(kAccurateDtOverTc), dir / "accurate", false);
  EXPECT_EQ(dt_accuracy_of(dir / "accurate").find("warning"), std::string::npos) << dt_accuracy_of(dir / "accurate");
  const double beyond = 0.5 * (kAccurateDtOverTc + kStableDtOverTc);
  start_run(profile_with(beyond), dir / "beyond", false);
  const std::string said = dt_accuracy_of(dir / "beyond");
  EXPECT_EQ(said.rfind("warning: dt = t_c/", 0), 0u) << said;
  std::ifstream log(dir / "beyond" / "log.txt");
  const std::string text(std::istreambuf_iterator<char>(log), {});
  EXPECT_NE(text.find(said.substr(0, said.find('\0'))), std::string::npos) << text;
}

TEST(PrepareDtProfile, DefaultsToTheCompressionsDtAndIsCheckedLikeIt) {
  const Profile p = parse_profile("[numerics]\ndt_over_tc = 0.04\n", "<t>");
  EXPECT_EQ(p.numerics.prepare_dt_over_tc, 0.04);
  EXPECT_NE(p.resolved.find("prepare_dt_over_tc = 0.04"), std::string::npos) << p.resolved;
  try {
    parse_profile("[numerics]\nprepare_dt_over_tc = 0.3\n", "<t>");
    FAIL() << "a preparation dt beyond the stability limit was accepted";
  } catch (const ProfileError& e) {
    EXPECT_NE(std::string(e.what()).find("numerics.prepare_dt_over_tc"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("stability limit"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace jamdem::test
