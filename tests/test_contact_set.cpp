// The contact set of a frame against an all-pairs reference, and the
// contacts that dynamic events break and make against the engine's own
// contact count.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <random>

#include "src/contact_set.hpp"
#include "src/run.hpp"
#include "tests/support.hpp"

namespace jamdem::test {
namespace {

namespace fs = std::filesystem;

// All pairs, minimum image: the definition, O(N^2).
std::vector<double> all_pairs(const std::vector<double> (&s)[3], const std::vector<double>& d, double L) {
  std::vector<double> pairs;
  for (std::size_t i = 0; i < d.size(); ++i)
    for (std::size_t j = i + 1; j < d.size(); ++j) {
      double r2 = 0;
      for (int a = 0; a < 3; ++a) r2 += std::pow(L * minimum_image(s[a][i] - s[a][j]), 2);
      if (r2 < std::pow(0.5 * (d[i] + d[j]), 2)) pairs.push_back(std::ldexp(static_cast<double>(i), 32) + j);
    }
  return pairs;
}

// Random polydisperse particles at volume fraction about `phi`, with
// unwrapped positions (images up to 3 boxes away).
void random_frame(std::size_t n, double phi, std::vector<double> (&s)[3], std::vector<double>& d, double& L) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(0, 1), size(0.8, 1.2);
  std::uniform_int_distribution<int> image(-3, 3);
  d.resize(n);
  double volume = 0;
  for (double& x : d) volume += std::pow(x = size(rng), 3) * std::acos(-1.0) / 6;
  L = std::cbrt(volume / phi);
  for (int a = 0; a < 3; ++a) {
    s[a].resize(n);
    for (double& x : s[a]) x = u(rng) + image(rng);
  }
}

TEST(ContactSet, AFrameHasTheContactsOfAllPairs) {
  for (const std::size_t n : {2000u, 40u}) {  // many cells a side, and a box too small for cells
    std::vector<double> s[3], d;
    double L;
    random_frame(n, 0.5, s, d, L);
    const std::vector<double> reference = all_pairs(s, d, L);
    ASSERT_GT(reference.size(), n / 2) << "the test needs contacts";
    EXPECT_EQ(frame_contacts(s, d, L), reference) << n << " particles";
  }
}

TEST(ContactSet, BrokenAndMadeAreTheSetDifferences) {
  const auto pair = [](double a, double b) { return std::ldexp(a, 32) + b; };
  const std::vector<double> before = {pair(0, 1), pair(0, 2), pair(3, 4)};
  const std::vector<double> after = {pair(0, 2), pair(1, 3), pair(3, 4), pair(4, 5)};
  EXPECT_EQ(contact_changes(before, after), std::make_pair(std::int64_t{1}, std::int64_t{2}));
  EXPECT_EQ(contact_changes(after, after), std::make_pair(std::int64_t{0}, std::int64_t{0}));
}

TEST(ContactSet, DynamicEventsBreakAndMakeWhatTheEnginesContactCountSays) {
  // Each event's made - broken, from frame_contacts of its two rows, against
  // the change of the force pass's count N C / 2 between the same rows.
  const fs::path dir = fs::temp_directory_path() / ("jamdem-contacts-" + std::to_string(::getpid()));
  const Profile profile = load_profile(JAMDEM_SOURCE_DIR "/tests/eventful.toml");
  start_run(profile, dir, true);
  const auto series = read_datasets(dir / "series.h5"), events = read_datasets(dir / "series.h5", "events");
  fs::remove_all(dir);
  const auto step = integers(series.at("step"));
  const auto coordination = doubles(series.at("coordination"));
  const auto start = integers(events.at("start_step")), end = integers(events.at("end_step"));
  const auto broken = integers(events.at("contacts_broken")), made = integers(events.at("contacts_made"));
  ASSERT_GE(start.size(), 1u) << "the profile no longer has an event: choose a slower rate";
  const double n = static_cast<double>(profile.scene.particles);
  const auto contacts_at = [&](std::int64_t s) {
    for (std::size_t k = 0; k < step.size(); ++k)
      if (step[k] == s) return std::llround(n * coordination[k] / 2);
    ADD_FAILURE() << "no row at step " << s;
    return 0LL;
  };
  std::int64_t changed = 0;
  for (std::size_t k = 0; k < start.size(); ++k) {
    EXPECT_GE(broken[k], 0);
    EXPECT_GE(made[k], 0);
    EXPECT_EQ(made[k] - broken[k], contacts_at(end[k]) - contacts_at(start[k])) << "event " << k;
    changed += broken[k];
  }
  EXPECT_GT(changed, 0) << "no event broke a contact";
}

}  // namespace
}  // namespace jamdem::test
