// Every ISA path of the binary (kernels/dispatch.hpp) that this CPU runs
// gives bitwise identical series and final states for the same profile, and
// a run stopped on one path continues on another as if it never stopped: a
// run may move between nodes of different CPUs.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <thread>

#include "kernels/dispatch.hpp"
#include "src/checkpoint.hpp"
#include "tests/run_binary.hpp"
#include "tests/support.hpp"

namespace jamdem::test {
namespace {

namespace fs = std::filesystem;

std::string read_file(const fs::path& p) {
  std::ifstream in(p);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// The binary on ISA path `isa`, to its end.
int run_on(const std::string& isa, const std::vector<std::string>& args) {
  ::setenv("JAMDEM_ISA", isa.c_str(), 1);
  const int status = wait_for_exit(spawn(JAMDEM_BINARY, args, true));
  ::unsetenv("JAMDEM_ISA");
  return status;
}

void expect_same_run(const fs::path& a, const fs::path& b) {
  expect_identical_datasets(read_datasets(a / "series.h5"), read_datasets(b / "series.h5"), "series");
  expect_identical_datasets(read_datasets(a / "series.h5", "events"), read_datasets(b / "series.h5", "events"), "events");
  const std::string profile = read_file(a / "profile.toml");
  const State sa = read_checkpoint(list_checkpoints(a).front(), profile);
  const State sb = read_checkpoint(list_checkpoints(b).front(), profile);
  ASSERT_EQ(sa.phase, Phase::Done);
  ASSERT_EQ(sb.phase, Phase::Done);
  ASSERT_EQ(sa.step, sb.step);
  for (std::size_t i = 0; i < sa.particles.size(); ++i) {
    ASSERT_EQ(sa.particles.sx[i], sb.particles.sx[i]) << "particle " << i;
    ASSERT_EQ(sa.particles.dsz[i], sb.particles.dsz[i]) << "particle " << i;
  }
}

TEST(IsaPaths, EveryPathGivesTheSameBitsAndTheyShareCheckpoints) {
  std::vector<std::string> paths;  // best first
  for (const IsaPath& p : isa_paths())
    if (missing_instructions(p).empty()) paths.push_back(p.name);
  if (paths.size() < 2) GTEST_SKIP() << "one ISA path only (a JAMDEM_NATIVE build, or a CPU without AVX2)";
  const fs::path dir = fs::temp_directory_path() / ("jamdem-isa-paths-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string profile = std::string(JAMDEM_SOURCE_DIR) + "/tests/eventful.toml";
  const std::vector<std::string> set = {"--set", "output.checkpoint_every_steps=20000", "--set",
                                        "protocol.phi_end=0.675", "--threads", "2"};
  auto args = [&](std::vector<std::string> a) {
    a.insert(a.end(), set.begin(), set.end());
    return a;
  };
  for (const std::string& isa : paths) {
    ASSERT_EQ(run_on(isa, args({"run", profile, "--out", (dir / isa).string()})), 0) << isa;
    EXPECT_NE(read_file(dir / isa / "log.txt").find(", " + isa + " ("), std::string::npos) << isa;
    if (isa != paths.front()) expect_same_run(dir / paths.front(), dir / isa);
  }

  // Stopped on the best path in the compression, continued on the baseline one.
  ::setenv("JAMDEM_ISA", paths.front().c_str(), 1);
  const pid_t pid = spawn(JAMDEM_BINARY, args({"run", profile, "--out", (dir / "moved").string()}), true);
  ::unsetenv("JAMDEM_ISA");
  for (int k = 0; k < 3000 && read_file(dir / "moved" / "log.txt").find("phase compression") == std::string::npos; ++k)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ::kill(pid, SIGTERM);
  wait_for_exit(pid);
  ASSERT_NE(read_file(dir / "moved" / "log.txt").find("stopped by SIGTERM"), std::string::npos);
  ASSERT_EQ(run_on(paths.back(), {"resume", (dir / "moved").string(), "--threads", "1"}), 0);
  expect_same_run(dir / paths.front(), dir / "moved");
  fs::remove_all(dir);
}

}  // namespace
}  // namespace jamdem::test
