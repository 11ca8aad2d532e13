// Determinism: the same short campaign on 1, 2 and 3 threads, or with
// another neighbour skin (so other rebuild times and memory orders), writes
// bitwise-identical series.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <omp.h>

#include <cstring>
#include <filesystem>

#include "src/campaign.hpp"
#include "src/h5.hpp"

namespace jamdem::test {
namespace {

namespace fs = std::filesystem;

// Every dataset under /series, as raw bytes.
std::map<std::string, std::vector<char>> read_series(const fs::path& file) {
  h5::Handle f(h5::check(H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), "open"), H5Fclose);
  h5::Handle g(h5::check(H5Gopen2(f, "series", H5P_DEFAULT), "open /series"), H5Gclose);
  std::map<std::string, std::vector<char>> out;
  hsize_t count = 0;
  H5Gget_num_objs(g, &count);
  for (hsize_t k = 0; k < count; ++k) {
    char name[128];
    H5Gget_objname_by_idx(g, k, name, sizeof name);
    h5::Handle d(h5::check(H5Dopen2(g, name, H5P_DEFAULT), name), H5Dclose);
    h5::Handle type(H5Dget_type(d), H5Tclose);
    h5::Handle space(H5Dget_space(d), H5Sclose);
    std::vector<char> bytes(H5Sget_simple_extent_npoints(space) * H5Tget_size(type));
    h5::check(H5Dread(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, bytes.data()), name);
    out[name] = std::move(bytes);
  }
  return out;
}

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
    run_campaign(parse_profile(kShortCampaign, "<determinism test>", set), base / name, false);
    return read_series(base / name / "series.h5");
  }
  static void expect_identical(const std::map<std::string, std::vector<char>>& a,
                               const std::map<std::string, std::vector<char>>& b, const std::string& what) {
    ASSERT_GE(a.at("step").size() / 8, 40u);
    ASSERT_EQ(a.size(), b.size());
    for (const auto& [name, bytes] : a) {
      ASSERT_EQ(b.at(name).size(), bytes.size()) << name;
      EXPECT_EQ(std::memcmp(b.at(name).data(), bytes.data(), bytes.size()), 0)
          << "/series/" << name << " differs " << what;
    }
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
}

}  // namespace
}  // namespace jamdem::test
