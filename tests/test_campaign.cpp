// Campaigns end to end: the local pool runs a plan; a task killed with
// SIGKILL, the pool killed with SIGKILL, or the pool stopped by SIGTERM, and
// the same command run again (even with another neighbour skin), give every
// run bitwise equal to the same run made on its own with `jamdem run`; a
// failing run does not stop the others.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <thread>
#include <toml++/toml.h>

#include "src/campaign_dir.hpp"
#include "src/campaign_status.hpp"
#include "src/checkpoint.hpp"
#include "src/run_directory.hpp"
#include "tests/run_binary.hpp"
#include "tests/support.hpp"

namespace jamdem::test {
namespace {

namespace fs = std::filesystem;

// Four runs of a few seconds each, checkpointing often.
const char* kBase = R"(
[scene]
particles = 300
[protocol]
mix_time = 20.0
prepare_rate = -1e-2
relax_time = 20.0
phi_start = 0.62
phi_end = 0.70
[numerics]
dt_over_tc = 0.02  # the paper's: the kills and signals below are timed for this many steps
[output]
every_phi = 5e-4
progress_every_s = 0.2
checkpoint_every_steps = 400
)";
const char* kPlan = R"(
[plan]
profile = "base.toml"
[axes]
scene.seed = [3, 4]
protocol.rate = [-2e-4, -4e-4]
)";
const char* kRuns[] = {"rate--2e-04_seed-3", "rate--2e-04_seed-4", "rate--4e-04_seed-3", "rate--4e-04_seed-4"};

std::string read_file(const fs::path& p) {
  std::ifstream in(p);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

class Campaigns : public ::testing::Test {
 protected:
  fs::path dir = fs::temp_directory_path() / ("jamdem-campaign-" + std::to_string(::getpid()) + "-" +
                                              ::testing::UnitTest::GetInstance()->current_test_info()->name());
  fs::path out = dir / "campaign";
  void SetUp() override {
    fs::create_directories(dir);
    std::ofstream(dir / "base.toml") << kBase;
    std::ofstream(dir / "plan.toml") << kPlan;
  }
  void TearDown() override { fs::remove_all(dir); }
  std::vector<std::string> pool_args() { return {"campaign", "run", (dir / "plan.toml").string(), "--out", out.string(), "--jobs", "2", "--progress", "0.5"}; }
  fs::path run_dir(const std::string& name) { return out / "runs" / name; }

  // Wait (at most 30 s) until the run's log holds `text` beyond `after`;
  // where it is.
  std::size_t wait_for_log(const std::string& name, const std::string& text, std::size_t after = 0) {
    for (int k = 0; k < 3000; ++k) {
      const std::size_t at = read_file(out / "logs" / (name + ".log")).find(text, after);
      if (at != std::string::npos) return at;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ADD_FAILURE() << name << "'s log never held '" << text << "'";
    return after;
  }
  void wait_until_compressing(const std::string& name) { wait_for_log(name, "phase compression"); }
  pid_t task_pid(const std::string& name) {
    return static_cast<pid_t>(toml::parse_file((out / "tasks" / (name + ".toml")).string())["pid"].value_or(0));
  }

  // Each run, made on its own, bitwise equal to the campaign's.
  void expect_runs_equal_to_single_runs() {
    for (const std::string name : kRuns) {
      const std::string seed = name.substr(name.rfind('-') + 1);
      const std::string rate = name.substr(5, name.find('_') - 5);
      const fs::path single = dir / "single" / name;
      const Result r = jamdem("run " + (dir / "base.toml").string() + " --set scene.seed=" + seed +
                              " --set protocol.rate=" + rate + " --out " + single.string() + " --threads 1");
      ASSERT_EQ(r.status, 0) << r.output;
      ASSERT_EQ(read_file(single / "profile.toml"), read_file(run_dir(name) / "profile.toml")) << name;
      expect_identical_datasets(read_datasets(single / "series.h5"), read_datasets(run_dir(name) / "series.h5"), name);
      expect_identical_datasets(read_datasets(single / "series.h5", "events"),
                                read_datasets(run_dir(name) / "series.h5", "events"), name);
      const std::string profile = read_file(single / "profile.toml");
      const State a = read_checkpoint(list_checkpoints(single).front(), profile);
      const State b = read_checkpoint(list_checkpoints(run_dir(name)).front(), profile);
      ASSERT_EQ(a.phase, Phase::Done);
      ASSERT_EQ(b.phase, Phase::Done) << name;
      ASSERT_EQ(a.step, b.step);
      for (std::size_t i = 0; i < a.particles.size(); ++i) {
        ASSERT_EQ(a.particles.sx[i], b.particles.sx[i]) << name << " particle " << i;
        ASSERT_EQ(a.particles.dsy[i], b.particles.dsy[i]) << name << " particle " << i;
      }
      EXPECT_TRUE(fs::exists(run_dir(name) / "summary.toml")) << name;
    }
  }
};

TEST_F(Campaigns, KilledTaskAndKilledPoolResumeByRerunningBitwise) {
  // 1. SIGKILL one task: the pool reports it and finishes the others.
  pid_t pool = spawn(JAMDEM_BINARY, pool_args());
  wait_until_compressing(kRuns[0]);
  ASSERT_EQ(::kill(task_pid(kRuns[0]), SIGKILL), 0);
  EXPECT_EQ(wait_for_exit(pool), 1);
  Result status = jamdem("campaign status " + out.string());
  EXPECT_NE(status.output.find("task died (killed by signal 9)"), std::string::npos) << status.output;
  EXPECT_NE(status.output.find("3 done"), std::string::npos) << status.output;

  // 2. Rerun, and SIGKILL the pool itself while it runs: its task dies with it.
  pool = spawn(JAMDEM_BINARY, pool_args());
  wait_for_log(kRuns[0], "[compression]", wait_for_log(kRuns[0], "(resume from checkpoint-"));  // stepping again
  const pid_t orphan = task_pid(kRuns[0]);
  ASSERT_EQ(::kill(pool, SIGKILL), 0);
  EXPECT_EQ(wait_for_exit(pool), 128 + SIGKILL);
  bool freed = false;
  for (int k = 0; k < 500 && !freed; ++k) {
    freed = !RunDirectory::locked(run_dir(kRuns[0]));
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_TRUE(freed) << "task " << orphan << " outlived its pool";
  // Killed, not finished: a task that outlived the pool would have run to
  // its end and recorded it.
  const Campaign c = read_campaign(out);
  EXPECT_EQ(read_task(c, c.find(kRuns[0])).outcome, "running") << "task " << orphan << " outlived its pool";

  // 3. Rerun to the end, the plan now with a thinner skin (the one key a
  // plan may change): the killed run resumes at it, and no bit changes.
  std::ofstream(dir / "plan.toml") << kPlan << "[numerics]\nskin = 0.04\n";
  EXPECT_EQ(wait_for_exit(spawn(JAMDEM_BINARY, pool_args())), 0);
  EXPECT_NE(read_file(out / "logs" / (std::string(kRuns[0]) + ".log")).find("neighbour skin 0.04 <d> for this sitting"),
            std::string::npos);
  status = jamdem("campaign status " + out.string() + " --json");
  EXPECT_NE(status.output.find("\"done\" : 4"), std::string::npos) << status.output;
  // The runs' wall times over their sittings, the killed run's three included, and their sum.
  const CampaignReport report = survey(read_campaign(out));
  double runs = 0;
  for (const RunView& v : report.views) runs += v.status.value().wall_seconds;
  EXPECT_GT(runs, 0);
  EXPECT_DOUBLE_EQ(report.totals.wall_seconds, runs);
  EXPECT_NE(status.output.find("\"wall_seconds\""), std::string::npos) << status.output;
  EXPECT_TRUE(fs::exists(out / "ensemble.toml"));  // a finished campaign analyzes itself
  expect_runs_equal_to_single_runs();
}

TEST_F(Campaigns, SigtermCheckpointsEveryRunAndExitsCleanly) {
  const pid_t pool = spawn(JAMDEM_BINARY, pool_args());
  wait_until_compressing(kRuns[0]);
  wait_until_compressing(kRuns[1]);
  ASSERT_EQ(::kill(pool, SIGTERM), 0);
  EXPECT_EQ(wait_for_exit(pool), 3);
  const Campaign c = read_campaign(out);
  for (int k : {0, 1}) {
    const RunView v = look_at(c, c.find(kRuns[k]));
    EXPECT_EQ(v.state, RunState::Stopped) << kRuns[k];
    EXPECT_EQ(v.task.outcome, "stopped");
    EXPECT_NE(read_file(run_dir(kRuns[k]) / "log.txt").find("stopped by SIGTERM"), std::string::npos);
  }
  EXPECT_EQ(look_at(c, c.find(kRuns[3])).state, RunState::Queued);
  EXPECT_EQ(wait_for_exit(spawn(JAMDEM_BINARY, pool_args())), 0);
  expect_runs_equal_to_single_runs();
}

// --only runs the runs its patterns name, says what waits, and exits 0 once
// they are done; the rest stay untouched until a run without it.
TEST_F(Campaigns, OnlyRunsTheChosenRunsAndTheOthersWait) {
  std::ofstream(dir / "short.toml") << std::string(kPlan) + "[protocol]\nphi_end = 0.63\n";
  const std::string run = "campaign run " + (dir / "short.toml").string() + " --out " + out.string();
  const Result none = jamdem(run + " --only 'rate--1e-04_*'");
  EXPECT_NE(none.status, 0);
  EXPECT_NE(none.output.find("--only matches no run"), std::string::npos) << none.output;
  const Result r = jamdem(run + " --only 'rate--2e-04_*' rate--4e-04_seed-4");
  EXPECT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("3 to run (1 left out by --only)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("1 others wait"), std::string::npos) << r.output;
  const Campaign c = read_campaign(out);
  for (int k : {0, 1, 3}) EXPECT_EQ(look_at(c, c.find(kRuns[k])).state, RunState::Done) << kRuns[k];
  EXPECT_FALSE(fs::exists(run_dir(kRuns[2])));
  EXPECT_FALSE(fs::exists(out / "ensemble.toml"));  // not analyzed until every run is done
  EXPECT_EQ(jamdem(run).status, 0);
  EXPECT_EQ(look_at(c, c.find(kRuns[2])).state, RunState::Done);
}

TEST_F(Campaigns, AFailingRunIsReportedAndTheOthersGoOn) {
  std::ofstream(dir / "short.toml") << std::string(kPlan) + "[protocol]\nphi_end = 0.63\n";
  const Campaign c = open_campaign(load_plan(dir / "short.toml"), out, false);
  std::ofstream(run_dir(kRuns[2])) << "in the way";  // a file where the run's directory belongs
  const Result r = jamdem("campaign run " + (dir / "short.toml").string() + " --out " + out.string());
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find(std::string(kRuns[2]) + ": '" + run_dir(kRuns[2]).string() + "' exists and is not a directory"),
            std::string::npos)
      << r.output;
  EXPECT_EQ(look_at(c, c.find(kRuns[2])).state, RunState::Failed);
  for (int k : {0, 1, 3}) EXPECT_EQ(look_at(c, c.find(kRuns[k])).state, RunState::Done) << kRuns[k];
  EXPECT_FALSE(fs::exists(out / "ensemble.toml"));  // not analyzed until every run is done
}

}  // namespace
}  // namespace jamdem::test
