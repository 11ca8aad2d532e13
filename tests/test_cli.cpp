// End-to-end: the jamdem binary on tiny profiles, and every bad input
// refused with a message that names the problem, touching nothing on disk.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

#include "tests/run_binary.hpp"

namespace {

namespace fs = std::filesystem;
using jamdem::test::jamdem;
using jamdem::test::jamdem_with_env;
using jamdem::test::Result;

class Cli : public ::testing::Test {
 protected:
  fs::path dir = fs::temp_directory_path() / ("jamdem-cli-" + std::to_string(::getpid()) + "-" +
                                              ::testing::UnitTest::GetInstance()->current_test_info()->name());
  void SetUp() override { fs::create_directories(dir); }
  void TearDown() override { fs::remove_all(dir); }
  std::string write(const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return (dir / name).string();
  }
  static std::string read(const fs::path& p) {
    std::ifstream in(p);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }
  // A campaign of a few seconds.
  std::string tiny() {
    return write("tiny.toml",
                 "[scene]\nparticles = 100\n[protocol]\nmix_time = 10.0\nprepare_rate = -1e-2\n"
                 "relax_time = 10.0\nphi_start = 0.55\nphi_end = 0.56\nrate = -1e-3\n"
                 "[output]\nevery_phi = 1e-3\n");
  }
  // Expect a refusal whose message holds `needle`.
  void refused(const std::string& args, const std::string& needle) {
    const Result r = jamdem(args);
    EXPECT_NE(r.status, 0) << args;
    EXPECT_NE(r.output.find(needle), std::string::npos) << "jamdem " << args << " said:\n" << r.output;
  }
};

TEST_F(Cli, TinyRunWritesItsRunDirectory) {
  const Result r = jamdem("run " + tiny() + " --out " + (dir / "run").string() + " --threads 2");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_TRUE(fs::exists(dir / "run" / "series.h5"));
  EXPECT_NE(read(dir / "run" / "profile.toml").find("particles = 100"), std::string::npos);
  EXPECT_NE(read(dir / "run" / "log.txt").find("done:"), std::string::npos);
  EXPECT_NE(r.output.find("t_c = "), std::string::npos);  // derived numbers printed at start
}

// bench --campaign times from the prepared state compressed --warmup steps
// further at the profile's rate: a state at a higher phi, said so.
TEST_F(Cli, BenchCampaignTimesFromAStateWarmedAtTheProfilesRate) {
  const std::string small = "--set scene.particles=200 --set protocol.mix_time=5 --set protocol.relax_time=5 "
                            "--threads 1 --steps 300 --repeat 1";
  const std::string demo = JAMDEM_SOURCE_DIR "/profiles/demo.toml ";
  const Result fresh = jamdem("bench " + demo + small);
  const Result warmed = jamdem("bench " + demo + "--campaign --warmup 4000 " + small);
  ASSERT_EQ(fresh.status, 0) << fresh.output;
  ASSERT_EQ(warmed.status, 0) << warmed.output;
  EXPECT_NE(fresh.output.find("phi = 0.6600, 1 threads"), std::string::npos) << fresh.output;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(warmed.output, m, std::regex("phi = ([0-9.]+) \\(prepared, then 4000 steps")))
      << warmed.output;
  // 4000 steps at XS and t_c/10 strain ln(phi) by 4000 |edot_v| dt = 0.0015.
  EXPECT_NEAR(std::stod(m[1]), 0.66 * std::exp(0.0015), 2e-4);
  EXPECT_NE(jamdem("bench " JAMDEM_SOURCE_DIR "/profiles/cycles-xs-n1000.toml --steps 10").output.find(
                "without [[protocol.legs]]"),
            std::string::npos);
}

#if defined(JAMDEM_NATIVE_BUILD)
TEST_F(Cli, ACpuWithoutTheCompiledInstructionsIsRefusedBeforeAnythingRuns) {
  if (!__builtin_cpu_supports("avx2")) GTEST_SKIP() << "this CPU has no AVX2: the native build does not use it";
  const std::string out = (dir / "run").string();
  const Result r = jamdem_with_env("JAMDEM_TEST_CPU_LACKS=avx2", "run " + tiny() + " --out " + out);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("needs instructions this CPU lacks: avx2"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("tools/setup on this machine builds one"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_EQ(jamdem_with_env("JAMDEM_TEST_CPU_LACKS=none", "keys").status, 0);
}
#else
// The dispatching build (kernels/dispatch.hpp) takes the best ISA path the
// CPU runs, names it in the log, and refuses a JAMDEM_ISA it cannot honour
// before anything runs.
TEST_F(Cli, TheBestIsaPathTheCpuRunsIsTakenAndAnImpossibleOneRefused) {
  if (!__builtin_cpu_supports("x86-64-v3")) GTEST_SKIP() << "this CPU has no AVX2 path to fall back to";
  const std::string out = (dir / "run").string();
  const Result r = jamdem_with_env("JAMDEM_TEST_CPU_LACKS=avx512f", "run " + tiny() + " --out " + out);
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(read(dir / "run" / "log.txt").find(", avx2 (x86-64-v3 kernels, the best this CPU runs)"), std::string::npos);
  fs::remove_all(out);

  const Result forced = jamdem_with_env("JAMDEM_ISA=avx512 JAMDEM_TEST_CPU_LACKS=avx512f", "run " + tiny() + " --out " + out);
  EXPECT_EQ(forced.status, 2);
  EXPECT_NE(forced.output.find("JAMDEM_ISA=avx512: this CPU lacks instructions that path needs: avx512f"),
            std::string::npos) << forced.output;
  EXPECT_NE(forced.output.find("this binary holds: avx512 avx2 x86-64"), std::string::npos) << forced.output;
  EXPECT_FALSE(fs::exists(out));
  const Result unknown = jamdem_with_env("JAMDEM_ISA=sse9", "keys");
  EXPECT_EQ(unknown.status, 2);
  EXPECT_NE(unknown.output.find("JAMDEM_ISA=sse9: no such path"), std::string::npos) << unknown.output;

  ASSERT_EQ(jamdem_with_env("JAMDEM_ISA=x86-64", "run " + tiny() + " --out " + out).status, 0);
  EXPECT_NE(read(dir / "run" / "log.txt").find(", x86-64 (x86-64 kernels, forced by JAMDEM_ISA)"), std::string::npos);
}
#endif

TEST_F(Cli, BadProfilesAreRefusedWithTheKeyNamed) {
  const std::string out = " --out " + (dir / "run").string();
  refused("run " + write("a.toml", "[scene]\nparticels = 10\n") + out, "unknown key 'scene.particels'");
  refused("run " + write("b.toml", "[scene]\nparticles = 2.5\n") + out, "'scene.particles' must be an integer");
  refused("run " + tiny() + " --set scene.particles=1" + out, "'scene.particles' must be between 2");
  refused("run " + tiny() + " --set scene.size_ratio=0.9" + out, "'scene.size_ratio' must be at least 1");
  refused("run " + tiny() + " --set protocol.phi_end=1.5" + out, "'protocol.phi_end' must lie strictly between 0 and 1");
  refused("run " + tiny() + " --set protocol.phi_end=0.5" + out, "must exceed protocol.phi_start");
  refused("run " + tiny() + " --set numerics.dt_over_tc=0.5" + out, "beyond the stability limit");
  refused("run " + (dir / "missing.toml").string() + out, "cannot read profile");
  refused("run " + tiny() + " --set nonsense" + out, "key=value");
  EXPECT_FALSE(fs::exists(dir / "run")) << "a refused run must not create its run directory";
}

TEST_F(Cli, ExistingRunDirectoryIsNotTouched) {
  fs::create_directories(dir / "run");
  write("run/series.h5", "precious");
  refused("run " + tiny() + " --out " + (dir / "run").string(), "--overwrite");
  EXPECT_EQ(read(dir / "run" / "series.h5"), "precious");
  // A bad profile with --overwrite is refused before anything is replaced.
  refused("run " + tiny() + " --set scene.seed=-1 --overwrite --out " + (dir / "run").string(), "scene.seed");
  EXPECT_EQ(read(dir / "run" / "series.h5"), "precious");
}

TEST_F(Cli, OverwriteReplacesEveryOutputOfTheRunAndNothingElse) {
  const std::string out = (dir / "run").string();
  ASSERT_EQ(jamdem("run " + tiny() + " --out " + out).status, 0);
  fs::create_directories(dir / "run" / "plots");
  write("run/plots/overview.png", "old figure");
  write("run/notes.txt", "mine");
  ASSERT_TRUE(fs::exists(dir / "run" / "summary.toml"));
  ASSERT_EQ(jamdem("run " + tiny() + " --set protocol.phi_end=0.555 --overwrite --out " + out + " --threads 1").status, 0);
  EXPECT_FALSE(fs::exists(dir / "run" / "plots")) << "the old run's figures were left behind";
  EXPECT_NE(read(dir / "run" / "summary.toml").find("rows"), std::string::npos);  // the new run's
  EXPECT_NE(read(dir / "run" / "profile.toml").find("phi_end = 0.555"), std::string::npos);
  EXPECT_EQ(read(dir / "run" / "notes.txt"), "mine");
}

TEST_F(Cli, BlowUpIsCaughtAndNamedAndTheLastGoodCheckpointKept) {
  // dt = 0.7 t_c is beyond even the two-sphere limit (2/pi t_c): collisions
  // explode, some hundred steps in. Checkpoints every 10 steps: the newest
  // kept must be the last one before the step the message names, not the
  // step-0 checkpoint that every run writes.
  const Result r = jamdem("run " + tiny() + " --set numerics.dt_over_tc=0.7 --set numerics.force_dt=true " +
                          "--set output.checkpoint_every_steps=10 --out " + (dir / "run").string());
  EXPECT_NE(r.status, 0);
  std::smatch m;
  ASSERT_TRUE(std::regex_search(r.output, m, std::regex("(blew up before|diameters at) step ([0-9]+)"))) << r.output;
  EXPECT_NE(r.output.find("particles"), std::string::npos) << r.output;
  const long bad = std::stol(m[2]);  // the first state known to be bad
  ASSERT_GE(bad, 20) << r.output;
  long newest = -1;
  for (const auto& e : fs::directory_iterator(dir / "run"))
    if (e.path().filename().string().starts_with("checkpoint-"))
      newest = std::max(newest, std::stol(e.path().filename().string().substr(11)));
  EXPECT_EQ(newest, (bad - 1) / 10 * 10) << r.output;
}

TEST_F(Cli, StatusDescribesARun) {
  ASSERT_EQ(jamdem("run " + tiny() + " --out " + (dir / "run").string()).status, 0);
  const Result r = jamdem("status " + (dir / "run").string());
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.output.find("not running"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("phase done"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("last checkpoint"), std::string::npos) << r.output;
  EXPECT_NE(jamdem("status " + dir.string()).status, 0);  // not a run directory
}

TEST_F(Cli, ASkinOutsideZeroToOneOnResumeIsRefusedTouchingNothing) {
  ASSERT_EQ(jamdem("run " + tiny() + " --out " + (dir / "run").string()).status, 0);
  const std::string log = read(dir / "run" / "log.txt");
  refused("resume " + (dir / "run").string() + " --skin 2", "--skin 2: the neighbour skin must lie between 0 and 1");
  refused("resume " + (dir / "run").string() + " --skin 0", "--skin 0: the neighbour skin must lie between 0 and 1");
  EXPECT_EQ(read(dir / "run" / "log.txt"), log);
}

TEST_F(Cli, CampaignSlurmWritesTheArrayAndRefusesWhatItCannotDo) {
  const std::string plan = write("plan.toml", "[plan]\nprofile = \"tiny.toml\"\n[axes]\nscene.seed = [1, 2, 3]\n");
  tiny();
  const std::string out = (dir / "campaign").string();
  refused("campaign slurm " + plan + " --out " + out + " --time 90min", "--time '90min': give the wall-time limit");
  refused("campaign slurm " + plan + " --out " + out + " --time 00:10:00 --signal-margin 900", "is not shorter than");
  const Result no_sbatch =
      jamdem_with_env("PATH=/nonexistent", "campaign slurm " + plan + " --out " + out + " --time 1:00:00 --submit");
  EXPECT_EQ(no_sbatch.status, 2);
  EXPECT_NE(no_sbatch.output.find("sbatch is not on PATH"), std::string::npos) << no_sbatch.output;
  EXPECT_FALSE(fs::exists(out)) << "a refusal wrote something";

  const Result r = jamdem("campaign slurm " + plan + " --out " + out + " --time 1-00:00:00 --threads 2 --partition p1");
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string script = read(dir / "campaign" / "slurm" / "array.sh");
  for (const char* line : {"#SBATCH --array=0-2\n", "#SBATCH --cpus-per-task=2\n", "#SBATCH --time=1-00:00:00\n",
                           "#SBATCH --signal=B:USR1@600\n", "#SBATCH --requeue\n", "#SBATCH --partition=p1\n",
                           "campaign task", "scontrol requeue", "jamdem='" JAMDEM_BINARY "'\n"})
    EXPECT_NE(script.find(line), std::string::npos) << line << " not in:\n" << script;
  EXPECT_NE(r.output.find("submit it with: sbatch"), std::string::npos) << r.output;
  const Result status = jamdem("campaign status " + out);
  EXPECT_NE(status.output.find("3 runs: 0 done, 0 running, 0 stopped, 0 failed, 3 queued"), std::string::npos)
      << status.output;
}

TEST_F(Cli, CampaignCommandsNameAMissingCampaignOrRun) {
  refused("campaign status " + (dir / "none").string(), "holds no campaign (no campaign.toml)");
  refused("campaign run " + (dir / "none.toml").string(), "cannot read plan");
  const std::string plan = write("plan.toml", "[plan]\nprofile = \"tiny.toml\"\n[axes]\nscene.seed = [1]\n");
  tiny();
  ASSERT_EQ(jamdem("campaign slurm " + plan + " --out " + (dir / "c").string() + " --time 1:00:00").status, 0);
  refused("campaign task " + (dir / "c").string() + " --run seed-9", "has no run 'seed-9'");
  refused("campaign task " + (dir / "c").string() + " --index 5", "--index 5 is beyond the campaign's 1 runs");
}

}  // namespace
