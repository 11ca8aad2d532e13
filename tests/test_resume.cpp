// Long campaigns: kill -9 at random moments (inside checkpoint writes too)
// and resume on other thread counts, bitwise identical to a run that never
// stopped; graceful signals; corrupted checkpoints; the one-writer lock.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <hdf5.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <fstream>
#include <optional>
#include <random>
#include <thread>

#include "src/checkpoint.hpp"
#include "src/profile.hpp"
#include "src/snapshots.hpp"
#include "src/status.hpp"
#include "tests/support.hpp"

extern char** environ;

namespace jamdem::test {
namespace {

namespace fs = std::filesystem;

// A campaign of a few seconds that checkpoints every 400 steps, so that a
// good share of random kills land inside checkpoint writes.
const char* kCampaign = R"(
[scene]
particles = 400
seed = 5
[protocol]
mix_time = 20.0
prepare_rate = -1e-2
relax_time = 20.0
phi_start = 0.62
phi_end = 0.70
rate = -3e-4
[numerics]
dt_over_tc = 0.02  # the paper's: the kills below are timed for this many steps
[output]
every_phi = 5e-4
progress_every_s = 0.2
checkpoint_every_steps = 400
)";

struct Process {
  pid_t pid = -1;
  // Whether it still runs (an exited one is left for wait() to reap).
  bool running() const {
    siginfo_t info{};
    return waitid(P_PID, pid, &info, WEXITED | WNOHANG | WNOWAIT) == 0 && info.si_pid == 0;
  }
  int wait() {
    int status = 0;
    waitpid(pid, &status, 0);
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }
};

// Start `jamdem args...` with OMP_NUM_THREADS = threads, output to `log`.
Process start(const std::vector<std::string>& args, int threads, const fs::path& log) {
  std::vector<std::string> env_strings;
  for (char** e = environ; *e; ++e)
    if (std::strncmp(*e, "OMP_NUM_THREADS=", 16) != 0) env_strings.push_back(*e);
  env_strings.push_back("OMP_NUM_THREADS=" + std::to_string(threads));
  std::vector<char*> env, argv;
  for (auto& s : env_strings) env.push_back(s.data());
  env.push_back(nullptr);
  std::vector<std::string> all = {JAMDEM_BINARY};
  all.insert(all.end(), args.begin(), args.end());
  for (auto& s : all) argv.push_back(s.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  Process p;
  EXPECT_EQ(posix_spawn(&p.pid, JAMDEM_BINARY, &actions, nullptr, argv.data(), env.data()), 0);
  posix_spawn_file_actions_destroy(&actions);
  return p;
}

std::string read_file(const fs::path& p) {
  std::ifstream in(p);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// Poll until `done()` holds or `p` has exited. No cap in wall time: on a
// loaded machine (the sanitized binary beside the rest of the suite) a run
// went 20x slower than alone, past every fixed cap tried; a run that hangs
// is ctest's timeout to catch.
template <class Done>
void wait_until(const Process& p, Done done) {
  while (!done() && p.running()) std::this_thread::sleep_for(std::chrono::milliseconds(10));
}

// Until the run of `p` has written `text` into its log.txt (or has ended).
void wait_for(const Process& p, const fs::path& run, const std::string& text) {
  wait_until(p, [&] { return read_file(run / "log.txt").find(text) != std::string::npos; });
}

class Resume : public ::testing::Test {
 protected:
  fs::path dir = fs::temp_directory_path() / ("jamdem-resume-" + std::to_string(::getpid()) + "-" +
                                              ::testing::UnitTest::GetInstance()->current_test_info()->name());
  fs::path profile = dir / "campaign.toml";
  fs::path log = dir / "output.txt";
  void SetUp() override {
    fs::create_directories(dir);
    std::ofstream(profile) << kCampaign;
  }
  void TearDown() override { fs::remove_all(dir); }
  int run(const std::string& out, int threads = 2) {
    return start({"run", profile.string(), "--out", (dir / out).string()}, threads, log).wait();
  }
  int resume(const std::string& out, int threads) {
    return start({"resume", (dir / out).string()}, threads, log).wait();
  }
  // A running run's newest checkpoint (published atomically), none before the first.
  std::optional<State> newest_checkpoint(const std::string& out) {
    try {
      const auto checkpoints = list_checkpoints(dir / out);
      if (checkpoints.empty()) return std::nullopt;
      return read_checkpoint(checkpoints.front(), read_file(dir / out / "profile.toml"));
    } catch (const std::exception&) {
      return std::nullopt;  // pruned between the listing and the read
    }
  }
  // The final particles of a run, from its last checkpoint.
  State final_state(const std::string& out) {
    return read_checkpoint(list_checkpoints(dir / out).front(), read_file(dir / out / "profile.toml"));
  }
  void expect_same_run(const std::string& a, const std::string& b, std::int64_t least_snapshots = 11) {
    const std::string between = "between " + a + " and " + b;
    expect_identical_datasets(read_datasets(dir / a / "series.h5"), read_datasets(dir / b / "series.h5"), between);
    expect_identical_datasets(read_datasets(dir / a / "series.h5", "events"),
                              read_datasets(dir / b / "series.h5", "events"), between);
    // The same snapshots, and an XDMF file that lists exactly them.
    std::int64_t snapshots = 0;
    for (; fs::exists(SnapshotWriter::file_of(dir / a, snapshots)); ++snapshots)
      expect_identical_datasets(read_datasets(SnapshotWriter::file_of(dir / a, snapshots), "/"),
                                read_datasets(SnapshotWriter::file_of(dir / b, snapshots), "/"), between);
    EXPECT_GE(snapshots, least_snapshots);
    EXPECT_FALSE(fs::exists(SnapshotWriter::file_of(dir / b, snapshots))) << between;
    EXPECT_EQ(read_file(dir / a / "snapshots.xdmf"), read_file(dir / b / "snapshots.xdmf"));
    const State sa = final_state(a), sb = final_state(b);
    EXPECT_EQ(sa.step, sb.step);
    EXPECT_EQ(sa.phase, Phase::Done);
    EXPECT_EQ(sb.phase, Phase::Done);
    for (std::size_t i = 0; i < sa.particles.size(); ++i) {
      ASSERT_EQ(sa.particles.sx[i], sb.particles.sx[i]) << "particle " << i;
      ASSERT_EQ(sa.particles.dsz[i], sb.particles.dsz[i]) << "particle " << i;
    }
  }
};

TEST_F(Resume, KilledTenTimesAndResumedIsBitwiseIdentical) {
  ASSERT_EQ(run("reference", 1), 0) << read_file(log);
  std::mt19937 rng(12345);
  std::uniform_int_distribution<int> pause_ms(50, 300);
  int kills = 0;
  Process p = start({"run", profile.string(), "--out", (dir / "victim").string()}, 2, log);
  for (int round = 0; round < 40 && kills < 12; ++round) {
    std::this_thread::sleep_for(std::chrono::milliseconds(pause_ms(rng)));
    if (::kill(p.pid, SIGKILL) == 0) ++kills;
    const int status = p.wait();
    if (status == 0) break;  // finished before the kill landed
    p = start({"resume", (dir / "victim").string()}, 1 + round % 3, log);
  }
  EXPECT_GE(kills, 10);
  if (p.pid > 0 && ::kill(p.pid, 0) == 0) {
    ASSERT_EQ(p.wait(), 0) << read_file(log);
  }
  if (final_state("victim").phase != Phase::Done) {
    ASSERT_EQ(resume("victim", 3), 0) << read_file(log);
  }
  expect_same_run("reference", "victim");
}

// A loading cycle killed in its unloading leg, then resumed on another
// thread count, is the uninterrupted cycle bit for bit.
TEST_F(Resume, ACycleKilledWhileUnloadingResumesBitwise) {
  std::string cycle = kCampaign;
  cycle.replace(cycle.find("phi_end = 0.70\n"), 15, "");
  std::ofstream(profile) << cycle << "[[protocol.legs]]\nphi = 0.70\n[[protocol.legs]]\nphi = 0.64\n";
  ASSERT_EQ(run("reference", 1), 0) << read_file(log);
  Process p = start({"run", profile.string(), "--out", (dir / "victim").string()}, 2, log);
  wait_for(p, dir / "victim", "leg 2 of 2");
  // Then until a checkpoint of the unloading leg exists, and a little more.
  wait_until(p, [&] {
    const auto newest = newest_checkpoint("victim");
    return newest && newest->leg >= 1;
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  ASSERT_EQ(::kill(p.pid, SIGKILL), 0);
  ASSERT_EQ(p.wait(), 128 + SIGKILL) << "the run ended before the kill: unloading is too short for this test";
  const State killed = final_state("victim");
  EXPECT_EQ(killed.leg, 1) << "the newest checkpoint is in the unloading leg";
  EXPECT_GT(killed.strain_rate, 0);
  ASSERT_EQ(resume("victim", 3), 0) << read_file(log);
  expect_same_run("reference", "victim");
}

// A quasi-static run killed in the middle of a FIRE minimisation, resumed
// on another thread count, is the uninterrupted run bit for bit.
TEST_F(Resume, AQuasistaticRunKilledMidMinimisationResumesBitwise) {
  std::string aqs = kCampaign;
  aqs.replace(aqs.find("phi_start = 0.62\nphi_end = 0.70\n"), 32,
              "phi_start = 0.655\nphi_end = 0.659\ndriving = \"quasistatic\"\n");
  std::ofstream(profile) << aqs << "[quasistatic]\ndphi = 1e-3\n";
  ASSERT_EQ(run("reference", 1), 0) << read_file(log);
  Process p = start({"run", profile.string(), "--out", (dir / "victim").string()}, 2, log);
  wait_until(p, [&] {
    const auto newest = newest_checkpoint("victim");
    return newest && newest->phase == Phase::Compression && newest->fire.iterations > 0;
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  ASSERT_EQ(::kill(p.pid, SIGKILL), 0);
  ASSERT_EQ(p.wait(), 128 + SIGKILL) << "the run ended before the kill: the compression is too short for this test";
  const State killed = final_state("victim");
  EXPECT_EQ(killed.phase, Phase::Compression);
  EXPECT_GT(killed.fire.iterations, 0) << "the newest checkpoint is in the middle of a minimisation";
  ASSERT_EQ(resume("victim", 3), 0) << read_file(log);
  expect_same_run("reference", "victim", 0);
}

TEST_F(Resume, SigtermAndSigintCheckpointAndExitCleanly) {
  ASSERT_EQ(run("reference"), 0) << read_file(log);
  for (int signal : {SIGTERM, SIGINT}) {
    const std::string out = signal == SIGTERM ? "term" : "int";
    Process p = start({"run", profile.string(), "--out", (dir / out).string()}, 2, log);
    wait_for(p, dir / out, "phase compression");
    ::kill(p.pid, signal);
    EXPECT_EQ(p.wait(), 0) << read_file(log);
    EXPECT_NE(read_file(dir / out / "log.txt").find("stopped by"), std::string::npos);
    EXPECT_NE(final_state(out).phase, Phase::Done);
    const double first_sitting = read_status(dir / out).value().wall_seconds;
    EXPECT_GT(first_sitting, 0);
    ASSERT_EQ(resume(out, 3), 0) << read_file(log);
    expect_same_run("reference", out);
    // The status adds the sittings' wall times, and the last line says so.
    EXPECT_GT(read_status(dir / out).value().wall_seconds, first_sitting);
    EXPECT_NE(read_file(dir / out / "log.txt").find("(all sittings: "), std::string::npos) << read_file(dir / out / "log.txt");
  }
}

TEST_F(Resume, CorruptedOrTruncatedNewestCheckpointFallsBackToThePrevious) {
  ASSERT_EQ(run("reference"), 0) << read_file(log);
  for (const std::string damage : {"garble", "truncate", "size"}) {
    Process p = start({"run", profile.string(), "--out", (dir / damage).string()}, 2, log);
    wait_for(p, dir / damage, "phase compression");
    ::kill(p.pid, SIGKILL);
    p.wait();
    // Two, or three when the kill fell between publishing the newest and
    // pruning the oldest (a window the resume handles like any other).
    const auto checkpoints = list_checkpoints(dir / damage);
    ASSERT_GE(checkpoints.size(), 2u);
    ASSERT_LE(checkpoints.size(), 3u);
    const fs::path newest = checkpoints.front();
    const auto size = fs::file_size(newest);
    if (damage == "truncate") {
      fs::resize_file(newest, size / 2);
    } else if (damage == "size") {  // a particle count no allocation can hold, in an intact file
      const hid_t file = H5Fopen(newest.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
      const hid_t count = H5Aopen(file, "particles", H5P_DEFAULT);
      const std::int64_t garbled = std::int64_t{1} << 40;  // 8 TB an array
      ASSERT_GE(H5Awrite(count, H5T_NATIVE_INT64, &garbled), 0);
      H5Aclose(count);
      H5Fclose(file);
    } else {
      std::fstream f(newest, std::ios::in | std::ios::out | std::ios::binary);
      f.seekp(static_cast<std::streamoff>(size / 4));  // the middle half: particle data
      f.write(std::string(size / 2, '#').data(), static_cast<std::streamsize>(size / 2));
    }
    ASSERT_EQ(resume(damage, 2), 0) << read_file(log);
    EXPECT_NE(read_file(dir / damage / "log.txt").find("passing over " + newest.filename().string()), std::string::npos)
        << damage << ":\n" << read_file(dir / damage / "log.txt");
    expect_same_run("reference", damage);
  }
}

TEST_F(Resume, NoIntactCheckpointIsAClearErrorAndDeletesNothing) {
  Process p = start({"run", profile.string(), "--out", (dir / "broken").string()}, 2, log);
  wait_for(p, dir / "broken", "phase relax");
  ::kill(p.pid, SIGKILL);
  p.wait();
  const auto checkpoints = list_checkpoints(dir / "broken");
  for (const fs::path& c : checkpoints) fs::resize_file(c, 100);
  EXPECT_NE(resume("broken", 2), 0);
  EXPECT_NE(read_file(log).find("no intact checkpoint"), std::string::npos) << read_file(log);
  EXPECT_EQ(list_checkpoints(dir / "broken").size(), checkpoints.size());
  EXPECT_TRUE(fs::exists(dir / "broken" / "series.h5"));
}

// A run killed before its first checkpoint (and its series) is refused as
// one, not as an imported state "holding checkpoints" (the kill tests' first
// kill lands there on a loaded machine).
TEST_F(Resume, ARunStoppedBeforeItsFirstCheckpointSaysSo) {
  ASSERT_EQ(run("early"), 0) << read_file(log);
  for (const fs::path& c : list_checkpoints(dir / "early")) fs::remove(c);
  fs::remove(dir / "early" / "series.h5");
  fs::remove(dir / "early" / "series-at-checkpoint.h5");
  EXPECT_NE(resume("early", 1), 0);
  EXPECT_NE(read_file(log).find("holds no checkpoint and no series.h5: the run was stopped before its first "
                                "checkpoint"), std::string::npos) << read_file(log);
  EXPECT_EQ(read_file(log).find("holds checkpoints but no series.h5"), std::string::npos) << read_file(log);
}

TEST_F(Resume, ADamagedSeriesIsRestoredFromTheCopyOfTheLastCheckpoint) {
  ASSERT_EQ(run("reference"), 0) << read_file(log);
  Process p = start({"run", profile.string(), "--out", (dir / "torn").string()}, 2, log);
  wait_for(p, dir / "torn", "[compression]");
  ::kill(p.pid, SIGKILL);
  p.wait();
  // What a write cut short by the kill can leave: a file HDF5 cannot read.
  const fs::path series = dir / "torn" / "series.h5";
  fs::resize_file(series, fs::file_size(series) / 3);
  ASSERT_EQ(resume("torn", 1), 0) << read_file(log);
  EXPECT_NE(read_file(dir / "torn" / "log.txt").find("restored the copy taken at the last checkpoint"),
            std::string::npos)
      << read_file(dir / "torn" / "log.txt");
  expect_same_run("reference", "torn");
}

TEST_F(Resume, OneWriterPerRunDirectory) {
  Process p = start({"run", profile.string(), "--out", (dir / "busy").string()}, 1, log);
  wait_for(p, dir / "busy", "phase mix");
  const fs::path second_log = dir / "second.txt";
  EXPECT_NE(start({"resume", (dir / "busy").string()}, 1, second_log).wait(), 0);
  EXPECT_NE(start({"run", profile.string(), "--overwrite", "--out", (dir / "busy").string()}, 1, second_log).wait(), 0);
  EXPECT_NE(read_file(second_log).find("another jamdem (pid " + std::to_string(p.pid) + ")"), std::string::npos)
      << read_file(second_log);
  // "phase mix" is logged just before the step-0 checkpoint: kill only once
  // it exists, so that there is something to resume.
  wait_until(p, [&] { return !list_checkpoints(dir / "busy").empty(); });
  ::kill(p.pid, SIGKILL);  // leaves a stale lock file behind
  p.wait();
  EXPECT_TRUE(fs::exists(dir / "busy" / "lock"));
  EXPECT_EQ(resume("busy", 2), 0) << read_file(log);  // the stale lock does not block
}

}  // namespace
}  // namespace jamdem::test
