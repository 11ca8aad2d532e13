// Cell grid, Morton keys and the particle reorder.
#include <gtest/gtest.h>

#include <algorithm>

#include "kernels/cells.hpp"
#include "src/prepare.hpp"
#include "tests/support.hpp"

namespace jamdem::test {
namespace {

TEST(Morton, KeysInterleaveBits) {
  EXPECT_EQ(morton_key(0, 0, 0), 0u);
  EXPECT_EQ(morton_key(1, 0, 0), 1u);
  EXPECT_EQ(morton_key(0, 1, 0), 2u);
  EXPECT_EQ(morton_key(0, 0, 1), 4u);
  EXPECT_EQ(morton_key(3, 3, 3), 63u);
  EXPECT_EQ(morton_key(2, 0, 0), 8u);
}

TEST(Morton, RanksAreAPermutationOfCells) {
  CellGrid g;
  g.resize(5);  // not a power of two
  std::vector<std::uint32_t> r = g.morton_rank;
  std::sort(r.begin(), r.end());
  for (std::uint32_t k = 0; k < r.size(); ++k) EXPECT_EQ(r[k], k);
}

TEST(Morton, ReorderSortsByCellThenIdAndKeepsEveryParticle) {
  const Profile profile = reduced_profile({"scene.particles=500"});
  State st = prepare(profile);
  const State original = st;
  CellGrid g;
  g.resize(6);
  st.particles.permute(morton_order(st.particles, g));
  const Particles& p = st.particles;
  for (std::size_t i = 1; i < p.size(); ++i) {
    const auto key = [&](std::size_t k) {
      return std::pair{g.rank_of(p.sx[k], p.sy[k], p.sz[k]), p.id[k]};
    };
    ASSERT_LT(key(i - 1), key(i));
  }
  for (std::size_t i = 0; i < p.size(); ++i) {  // every field moved with its particle
    EXPECT_EQ(p.sx[i], original.particles.sx[p.id[i]]);
    EXPECT_EQ(p.dsy[i], original.particles.dsy[p.id[i]]);
    EXPECT_EQ(p.diameter[i], original.particles.diameter[p.id[i]]);
  }
  // The order is a function of positions and ids: reordering again changes nothing.
  std::vector<std::uint32_t> again = morton_order(p, g);
  for (std::uint32_t k = 0; k < again.size(); ++k) EXPECT_EQ(again[k], k);
}

}  // namespace
}  // namespace jamdem::test
