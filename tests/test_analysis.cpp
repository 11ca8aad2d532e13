// jamdem analyze: the fits on synthetic data, and a short real run.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <toml++/toml.h>

#include "src/analysis.hpp"
#include "src/run.hpp"
#include "src/series_writer.hpp"
#include "tests/support.hpp"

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

TEST(Analysis, EachEventsShiftOfTheJammingDensity) {
  // A synthetic series: jammed from the first row, p on the line through
  // phi_J = 0.64 up to an event at 0.66-0.662, on the line through 0.645
  // after it; a second event near the end leaves a stretch too short to fit.
  const fs::path dir = fs::temp_directory_path() / ("jamdem-analysis-shift-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  {
    SeriesAttributes a;
    a.numbers = {{"mean_diameter", 1.0}, {"stiffness", 1.0}};
    SeriesWriter series((dir / "series.h5").string(), a);
    for (int k = 0; k <= 400; ++k) {
      Sample s;
      s.phi = 0.64 + 1e-4 * k;
      s.energy_ratio = k == 0 ? 2.0 : 1e-6;  // K falls through 1 at once
      s.affine_energy_ratio = 1e-7;
      s.bulk_modulus = NAN;
      s.coordination_nonrattler = 6.5;
      s.pressure = 0.5 * (s.phi - (s.phi < 0.661 ? 0.64 : 0.645));
      series.append(s);
    }
    Event first, second;
    first.phi_start = 0.66, first.phi_end = 0.662;
    second.phi_start = 0.6795, second.phi_end = 0.6799;
    series.append(first);
    series.append(second);
  }
  analyze_run(dir);
  const toml::table summary = toml::parse_file((dir / "summary.toml").string());
  const toml::array& shifts = *summary["event_phi_J"].as_array();
  ASSERT_EQ(shifts.size(), 1u);  // the second event has 2 rows after it
  const toml::table& e = *shifts[0].as_table();
  EXPECT_EQ(e.at("event").value<std::int64_t>(), 0);
  EXPECT_NEAR(e.at("phi_J_before").value<double>().value(), 0.64, 1e-9);
  EXPECT_NEAR(e.at("shift").value<double>().value(), 0.005, 1e-9);
  fs::remove_all(dir);
}

TEST(Analysis, ShortRealRun) {
  const fs::path out = fs::temp_directory_path() / ("jamdem-analysis-" + std::to_string(::getpid()));
  start_run(parse_profile("[scene]\nparticles = 400\n[protocol]\nmix_time = 20.0\nprepare_rate = -1e-2\n"
                             "relax_time = 20.0\nphi_start = 0.62\nphi_end = 0.70\nrate = -1e-3\n"
                             "[numerics]\ndt_over_tc = 0.02\n[output]\nevery_phi = 2e-4\nprogress_every_s = 1000.0\n",
                             "<analysis test>"),
               out, false);
  ASSERT_TRUE(fs::exists(out / "summary.toml"));  // a finished campaign writes its summary
  fs::remove(out / "summary.toml");
  analyze_run(out);
  const toml::table summary = toml::parse_file((out / "summary.toml").string());
  const double phi_J = summary["jamming"]["phi_J"].value<double>().value();
  // From the series itself: phi_J lies between the rows where K first falls below 1.
  const auto columns = read_datasets(out / "series.h5");
  const auto column = [&](const char* name) {
    const std::vector<char>& bytes = columns.at(name);
    std::vector<double> v(bytes.size() / sizeof(double));
    std::memcpy(v.data(), bytes.data(), bytes.size());
    return v;
  };
  const std::vector<double> phi = column("phi"), K = column("energy_ratio");
  std::size_t below = 1;
  while (below < K.size() && !(K[below] < 1 && K[below - 1] >= 1)) ++below;
  ASSERT_LT(below, K.size());
  EXPECT_GE(phi_J, phi[below - 1]);
  EXPECT_LE(phi_J, phi[below]);
  // Two independent estimates of jamming agree: where K falls through 1
  // (kinetic energy), and where the state line p = p0 (phi - phi_J) of the
  // pressures above it extrapolates to p = 0 (0.0006 apart in this run, so
  // this catches shifts of 0.002 and more).
  const toml::array& lines = *summary["state_line"].as_array();
  ASSERT_GE(lines.size(), 1u);
  const toml::table& line = *lines[0].as_table();
  EXPECT_NEAR(line.at("phi_J").value<double>().value(), phi_J, 1e-3);
  // C* reaches the isostatic 6 only above the first K < 1, at this fast rate.
  const double phi_6 = summary["jamming"]["phi_isostatic"].value<double>().value_or(NAN);
  EXPECT_GT(phi_6, phi_J);
  EXPECT_LT(phi_6, 0.70);
  EXPECT_GT(line.at("p0").value<double>().value(), 0);  // pressure rises above jamming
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
