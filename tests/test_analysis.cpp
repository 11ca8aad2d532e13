// jamdem analyze: the fits on synthetic data, and a short real run.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <toml++/toml.h>

#include "src/analysis.hpp"
#include "src/campaign.hpp"

namespace jamdem::test {
namespace {

namespace fs = std::filesystem;

TEST(Analysis, StateLineOfAnExactLine) {
  std::vector<double> phi, p;
  for (int k = 0; k < 20; ++k) {
    phi.push_back(0.65 + 1e-3 * k);
    p.push_back(0.3 * (phi.back() - 0.6432));
  }
  const StateLine line = fit_state_line(phi, p);
  EXPECT_NEAR(line.p0, 0.3, 1e-9);
  EXPECT_NEAR(line.phi_J, 0.6432, 1e-9);
  EXPECT_EQ(line.rows, 20);
}

TEST(Analysis, FirstJammingInterpolatesLogK) {
  const std::vector<double> phi = {0.60, 0.61, 0.62, 0.63, 0.64};
  const std::vector<double> K = {INFINITY, 100, 10, 0.1, 5};  // falls through 1 halfway (in log) between 0.62 and 0.63
  EXPECT_NEAR(first_jamming(phi, K), 0.625, 1e-12);
  EXPECT_TRUE(std::isnan(first_jamming(phi, std::vector<double>(5, 3.0))));
}

TEST(Analysis, ShortRealRun) {
  const fs::path out = fs::temp_directory_path() / ("jamdem-analysis-" + std::to_string(::getpid()));
  run_campaign(parse_profile("[scene]\nparticles = 400\n[protocol]\nmix_time = 20.0\nprepare_rate = -1e-2\n"
                             "relax_time = 20.0\nphi_start = 0.62\nphi_end = 0.70\nrate = -1e-3\n"
                             "[output]\nevery_phi = 2e-4\nprogress_every_s = 1000.0\n",
                             "<analysis test>"),
               out, false);
  analyze_run(out);
  const toml::table summary = toml::parse_file((out / "summary.toml").string());
  const double phi_J = summary["jamming"]["phi_J"].value<double>().value();
  EXPECT_GT(phi_J, 0.62);  // polydisperse w = 2 spheres jam well above random close packing of monodisperse
  EXPECT_LT(phi_J, 0.70);
  // C* reaches the isostatic 6 only above the first K < 1, at this fast rate.
  const double phi_6 = summary["jamming"]["phi_isostatic"].value<double>().value_or(NAN);
  EXPECT_GT(phi_6, phi_J);
  EXPECT_LT(phi_6, 0.70);
  const toml::array& lines = *summary["state_line"].as_array();
  ASSERT_GE(lines.size(), 1u);
  EXPECT_GT(lines[0].as_table()->at("p0").value<double>().value(), 0);  // pressure rises above jamming
  EXPECT_GE(summary["rows"].value<std::int64_t>().value(), 400);  // every 2e-4 over 0.08
  // K follows the affine K_a: its ratio is finite and far above 1 at this rate.
  const toml::array& baseline = *summary["K_baseline"].as_array();
  ASSERT_GE(baseline.size(), 2u);
  const double ratio = baseline.back().as_table()->at("median_K_over_K_a").value<double>().value();
  EXPECT_GT(ratio, 1);
  EXPECT_TRUE(std::isfinite(ratio));
  fs::remove_all(out);
}

}  // namespace
}  // namespace jamdem::test
