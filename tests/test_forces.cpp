// Contact forces and contact sets against the O(N^2) reference, at random
// moments of a fast compression, across the periodic boundary and after the
// Morton reorders of neighbour rebuilds; and the rebuild rule checked at
// every step while the box shrinks.
#include <gtest/gtest.h>

#include <cmath>

#include "src/prepare.hpp"
#include "tests/support.hpp"

namespace jamdem::test {
namespace {

// A compressed, moving polydisperse packing (reduced units).
struct Packing {
  Profile profile = reduced_profile({"scene.particles=400", "scene.seed=7"});
  State st = prepare(profile);
  Engine engine{profile, st};
  Packing() {
    compress_to(engine, st, 0.62, -0.02);
    st.strain_rate = -0.01;  // keep compressing through the checks
    st.phase_start_box = st.box_length(engine.dt());
    st.phase_start_step = st.step;
  }
};

double largest(const std::vector<double>& a, const std::vector<double>& b, const std::vector<double>& c) {
  double m = 0;
  for (std::size_t i = 0; i < a.size(); ++i) m = std::max({m, std::abs(a[i]), std::abs(b[i]), std::abs(c[i])});
  return m;
}

TEST(ContactForces, MatchBruteForceThroughACompression) {
  Packing pk;
  int crossing_contacts = 0;
  const std::int64_t builds_before = pk.engine.neighbours().builds;
  for (int check = 0; check < 20; ++check) {
    for (int k = 0; k < 37 + 13 * check; ++k) pk.engine.advance(false);
    // The forces the next step computes are those of the state before it.
    const State before = pk.st;
    const double L = before.box_length(pk.engine.dt());
    const Reference ref = brute_force_forces(before, pk.engine.law(), L, pk.engine.dt());
    pk.engine.advance(true);
    const Particles& p = pk.st.particles;  // possibly reordered by a rebuild
    const std::vector<std::uint32_t> index = before.particles.index_of_id();
    const double scale = largest(ref.fx, ref.fy, ref.fz);
    ASSERT_GT(scale, 0);
    for (std::size_t i = 0; i < p.size(); ++i) {
      const std::uint32_t b = index[p.id[i]];
      ASSERT_NEAR(p.fx[i], ref.fx[b], 1e-10 * scale) << "particle id " << p.id[i];
      ASSERT_NEAR(p.fy[i], ref.fy[b], 1e-10 * scale) << "particle id " << p.id[i];
      ASSERT_NEAR(p.fz[i], ref.fz[b], 1e-10 * scale) << "particle id " << p.id[i];
    }
    long listed = 0;
    for (std::uint32_t c : pk.engine.contacts().contacts) listed += c;
    EXPECT_EQ(listed / 2, ref.contacts);
    // Count contacts that wrap around the box (the test must see some).
    for (std::size_t i = 0; i < p.size(); ++i)
      for (std::uint32_t e = pk.engine.neighbours().offset[i]; e < pk.engine.neighbours().offset[i + 1]; ++e) {
        const std::uint32_t j = pk.engine.neighbours().neighbour[e];
        const double ds = std::abs(before.particles.sx[index[p.id[i]]] - before.particles.sx[index[p.id[j]]]);
        crossing_contacts += pk.engine.contacts().in_contact[e] && ds > 0.5;
      }
  }
  EXPECT_GT(crossing_contacts, 0) << "no contact across the periodic boundary was checked";
  EXPECT_GT(pk.engine.neighbours().builds, builds_before + 2) << "too few Morton reorders were checked";
}

TEST(NeighbourList, RebuildRuleNeverMissesAContactWhileTheBoxShrinks) {
  Packing pk;
  pk.st.strain_rate = -0.005;  // phi 0.62 -> 0.71 in 1500 steps: the shrinking box eats the skin
  pk.st.phase_start_box = pk.st.box_length(pk.engine.dt());
  pk.st.phase_start_step = pk.st.step;
  for (int k = 0; k < 1500; ++k) {
    const double L = pk.st.box_length(pk.engine.dt());
    const Reference ref = brute_force_forces(pk.st, pk.engine.law(), L, pk.engine.dt());
    pk.engine.advance(true);
    long listed = 0;
    for (std::uint32_t c : pk.engine.contacts().contacts) listed += c;
    ASSERT_EQ(listed / 2, ref.contacts) << "step " << k;
  }
}

TEST(NeighbourList, MarginFollowsTheDerivation) {
  NeighbourList list;
  list.box_at_build = 10;
  list.skin = 0.1;
  list.sigma_min = 0.5;
  list.sigma_max = 1.5;
  EXPECT_DOUBLE_EQ(list.displacement_margin(10), 0.1);
  // compressed by 1%: lambda skin - 0.01 sigma_max
  EXPECT_NEAR(list.displacement_margin(9.9), 0.99 * 0.1 - 0.01 * 1.5, 1e-15);
  // expanded by 1%: the smallest sigma bounds the gain
  EXPECT_NEAR(list.displacement_margin(10.1), 1.01 * 0.1 + 0.01 * 0.5, 1e-15);
}

}  // namespace
}  // namespace jamdem::test
