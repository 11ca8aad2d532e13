// The portable twin (jamdem-portable: baseline x86-64, what SLURM arrays
// run) and the native build (-march=native) give bitwise identical series and
// final states for the same profile, and a run stopped by one continues in
// the other as if it never stopped: a run may move between nodes.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <thread>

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

#ifdef JAMDEM_PORTABLE_BINARY
int run(const char* binary, const std::vector<std::string>& args) { return wait_for_exit(spawn(binary, args, true)); }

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
#endif

TEST(Portable, NativeAndPortableBuildsGiveTheSameBitsAndShareCheckpoints) {
#ifndef JAMDEM_PORTABLE_BINARY
  GTEST_SKIP() << "this build has no portable twin (JAMDEM_NATIVE=OFF: jamdem itself is portable)";
#else
  const fs::path dir = fs::temp_directory_path() / ("jamdem-portable-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string profile = std::string(JAMDEM_SOURCE_DIR) + "/tests/eventful.toml";
  const std::vector<std::string> set = {"--set", "output.checkpoint_every_steps=20000", "--set",
                                        "protocol.phi_end=0.675", "--threads", "2"};
  auto args = [&](std::vector<std::string> a) {
    a.insert(a.end(), set.begin(), set.end());
    return a;
  };
  ASSERT_EQ(run(JAMDEM_BINARY, args({"run", profile, "--out", (dir / "native").string()})), 0);
  ASSERT_EQ(run(JAMDEM_PORTABLE_BINARY, args({"run", profile, "--out", (dir / "portable").string()})), 0);
  expect_same_run(dir / "native", dir / "portable");
  EXPECT_NE(read_file(dir / "native" / "log.txt").find(", native ("), std::string::npos);
  EXPECT_EQ(read_file(dir / "portable" / "log.txt").find(", native ("), std::string::npos);

  // Stopped by the native build in the compression, continued by the portable one.
  const pid_t pid = spawn(JAMDEM_BINARY, args({"run", profile, "--out", (dir / "moved").string()}), true);
  for (int k = 0; k < 3000 && read_file(dir / "moved" / "log.txt").find("phase compression") == std::string::npos; ++k)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ::kill(pid, SIGTERM);
  wait_for_exit(pid);
  ASSERT_NE(read_file(dir / "moved" / "log.txt").find("stopped by SIGTERM"), std::string::npos);
  ASSERT_EQ(run(JAMDEM_PORTABLE_BINARY, {"resume", (dir / "moved").string(), "--threads", "1"}), 0);
  expect_same_run(dir / "native", dir / "moved");
  fs::remove_all(dir);
#endif
}

}  // namespace
}  // namespace jamdem::test
