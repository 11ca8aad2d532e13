// The neighbour skin's rule (src/skin_rule.hpp): on synthetic list lives,
// and in the engine, where it must thicken the skin while lists are used up
// fast and leave it at the profile's once they last.
#include <gtest/gtest.h>

#include <cmath>

#include "src/prepare.hpp"
#include "src/skin_rule.hpp"
#include "tests/support.hpp"

namespace jamdem::test {
namespace {

TEST(SkinRule, TheProfilesSkinWhereListsLast) {
  const SkinRule rule(0.1, 1.0);
  EXPECT_EQ(rule.skin_for(0), 0.1);
  EXPECT_EQ(rule.skin_for(0.1 / 100000), 0.1);  // s* = 0.006 <d>: below the floor
}

TEST(SkinRule, TheCheapestSkinWhereListsAreUsedUpFastWithinHalfADiameter) {
  // A skin of 0.1 <d> used up in 48 steps (N = 27000 fresh from its
  // preparation uses it up in 24): s* = sqrt(60 <d> 0.1 <d> / 48) = 0.35 <d>.
  const SkinRule rule(0.1, 1.0);
  EXPECT_NEAR(rule.skin_for(0.1 / 48), std::sqrt(60 * 0.1 / 48), 1e-15);
  // In lengths: the same in a profile whose <d> is 2.
  EXPECT_NEAR(SkinRule(0.2, 2.0).skin_for(0.2 / 48), 2 * std::sqrt(60 * 0.1 / 48), 1e-15);
  EXPECT_EQ(rule.skin_for(0.1), 0.5);  // a skin used up a step: half a diameter at most
}

TEST(SkinRule, ThinsAThickListWhenTheSavedEntriesPayForTheBuild) {
  const SkinRule rule(0.05, 1.0);
  // A list of 0.3 <d> from a hot stretch, now used up at 1e-6 <d> a step
  // (s* = 0.05): it would last 2.5e5 more steps at 0.25 <d> too thick.
  EXPECT_TRUE(rule.worth_thinning(0.3, 0.25, 1e-6));
  EXPECT_TRUE(rule.worth_thinning(0.3, 0.25, 0));  // not used at all: last forever
  // Used up nearly at the rate it was built for: no gain worth a build.
  EXPECT_FALSE(rule.worth_thinning(0.3, 0.25, 0.3 * 0.3 / 60 * 0.9));
  // Thicker than s* by 0.02 <d>, but with 100 steps left: 2 <d> steps, not 60.
  EXPECT_FALSE(rule.worth_thinning(0.07, 1e-4, 1e-6));
  EXPECT_FALSE(rule.worth_thinning(0.05, 0.04, 0));  // at the floor already
}

TEST(SkinRule, NearRowsAreThinnerThanTheBuildWhereListsAreUsedUpFast) {
  const SkinRule rule(0.1, 1.0);
  // A skin of 0.1 <d> used up in 24 steps: the build's s* is 0.5 <d>, near
  // rows' sqrt(2 <d> 0.1 <d> / 24) = 0.09 <d>, raised to the floor.
  EXPECT_EQ(rule.near_skin_for(0.1 / 24), 0.1);
  EXPECT_NEAR(rule.near_skin_for(0.1), std::sqrt(2 * 0.1), 1e-15);
  EXPECT_LT(rule.near_skin_for(0.1 / 2), rule.skin_for(0.1 / 2));
  EXPECT_EQ(rule.near_skin_for(0), 0.1);  // lists that last: no near rows thinner than the build
  // Near rows of 0.3 <d> used up at 1e-6 a step are worth filtering again
  // at 0.1, unless they are used up in 5 more steps anyway (1 <d> step saved, not 2).
  EXPECT_TRUE(rule.worth_filtering(0.3, 0.25, 1e-6));
  EXPECT_FALSE(rule.worth_filtering(0.3, 5e-6, 1e-6));
  EXPECT_FALSE(rule.worth_filtering(0.1, 0.05, 0));  // at the floor already
}

TEST(SkinRule, TheEngineThickensTheSkinUnderFastCompressionAndListsStayExact) {
  // Compressed fast, the shrinking box eats a thin skin in a few steps; the
  // rule thickens the build's skin, the force pass runs over near rows, and
  // every contact is still in both (brute force: the contacts measured
  // over the build's lists, the forces over the near rows).
  const Profile profile = reduced_profile({"scene.particles=400", "scene.seed=7", "numerics.skin=0.02"});
  State st = prepare(profile);
  Engine engine{profile, st};
  compress_to(engine, st, 0.60, -0.02);
  strain_from_now(st, engine.dt(), -0.005);
  double thickest = 0;
  for (int k = 0; k < 600; ++k) {
    const double L = st.box_length(engine.dt());
    const std::vector<std::uint32_t> index = st.particles.index_of_id();
    const Reference ref = brute_force_forces(st, engine.law(), L, engine.dt());
    engine.advance(true);
    thickest = std::max(thickest, engine.neighbours().built_skin);
    long listed = 0;
    for (std::uint32_t c : engine.contacts().contacts) listed += c;
    ASSERT_EQ(listed / 2, ref.contacts) << "step " << k;
    const Particles& p = st.particles;  // possibly reordered by a rebuild
    for (std::size_t i = 0; i < p.size(); ++i) {
      const double scale = 1e-10 * (std::abs(ref.fx[index[p.id[i]]]) + std::abs(ref.fy[index[p.id[i]]]) + 1);
      ASSERT_NEAR(p.fx[i], ref.fx[index[p.id[i]]], scale) << "step " << k << ", particle id " << p.id[i];
      ASSERT_NEAR(p.fy[i], ref.fy[index[p.id[i]]], scale) << "step " << k << ", particle id " << p.id[i];
    }
  }
  EXPECT_GT(thickest, 0.08) << "the skin stayed near the profile's 0.02 <d>";
  EXPECT_LE(thickest, 0.5);
  EXPECT_GT(engine.neighbours().near_filters, 10) << "the force pass never ran over near rows";
  // Then held at constant volume with the background damping on: once the
  // packing has cooled, the thick list is built again at the profile's skin.
  strain_from_now(st, engine.dt(), 0);
  Engine cooling{reduced_profile({"scene.particles=400", "scene.seed=7", "numerics.skin=0.02",
                                  "contact.background_viscosity=0.5"}),
                 st};
  std::int64_t steps = 0;
  while (cooling.neighbours().skin != 0.02 && steps < 40000) cooling.run(1000, false), steps += 1000;
  EXPECT_EQ(cooling.neighbours().skin, 0.02) << "after " << steps << " steps at rest";
}

}  // namespace
}  // namespace jamdem::test
