// Determinism: the same short campaign on 1, 2 and 3 threads, or with
// another neighbour skin (so other rebuild times, near rows and memory
// orders), writes bitwise-identical series.
#include <gtest/gtest.h>
#include <omp.h>

#include <cstring>
#include <filesystem>

#include "src/run.hpp"
#include "tests/support.hpp"

namespace jamdem::test {
namespace {

namespace fs = std::filesystem;

const char* kShortCampaign = R"(
[scene]
particles = 400
seed = 11
[protocol]
mix_time = 20.0
prepare_rate = -1e-2
relax_time = 20.0
phi_start = 0.62
phi_end = 0.66
rate = -1e-3
[output]
every_phi = 1e-3
progress_every_s = 1000.0
)";

class Determinism : public ::testing::Test {
 protected:
  fs::path base = fs::temp_directory_path() / ("jamdem-determinism-" + std::to_string(::getpid()));
  void TearDown() override { fs::remove_all(base); }
  std::map<std::string, std::vector<char>> run(const std::string& name, const std::vector<std::string>& set) {
    start_run(parse_profile(kShortCampaign, "<determinism test>", set), base / name, false);
    return read_datasets(base / name / "series.h5");
  }
  static void expect_identical(const std::map<std::string, std::vector<char>>& a,
                               const std::map<std::string, std::vector<char>>& b, const std::string& what) {
    ASSERT_GE(a.at("step").size() / 8, 40u);
    expect_identical_datasets(a, b, what);
  }
};

TEST_F(Determinism, SeriesIsBitwiseIdenticalOnOneTwoAndThreeThreads) {
  const int saved = omp_get_max_threads();
  omp_set_num_threads(1);
  const auto reference = run("1", {});
  for (int threads : {2, 3}) {
    omp_set_num_threads(threads);
    expect_identical(reference, run(std::to_string(threads), {}),
                     "between 1 and " + std::to_string(threads) + " threads");
  }
  omp_set_num_threads(saved);
}

TEST_F(Determinism, SeriesIsBitwiseIdenticalForAnySkin) {
  const auto thin = run("thin", {"numerics.skin=0.05"});
  const auto thick = run("thick", {"numerics.skin=0.25"});
  expect_identical(thin, thick, "between skins 0.05 and 0.25");
  // At the build's ceiling of 0.5 <d> (src/skin_rule.hpp) no near rows are
  // thinner than the build: the force pass always runs over built rows.
  expect_identical(thin, run("ceiling", {"numerics.skin=0.5"}), "between skins 0.05 and 0.5");
}

}  // namespace
}  // namespace jamdem::test
