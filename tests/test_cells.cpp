// Cell grid, Morton keys and the particle reorder.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "kernels/cells.hpp"
#include "kernels/neighbours.hpp"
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
  // ranked in Morton key order
  std::vector<std::uint32_t> key_of_rank(r.size());
  for (std::uint32_t c = 0; c < r.size(); ++c) key_of_rank[g.morton_rank[c]] = morton_key(c % 5, c / 5 % 5, c / 25);
  for (std::size_t k = 1; k < key_of_rank.size(); ++k) EXPECT_LT(key_of_rank[k - 1], key_of_rank[k]) << k;
}

TEST(CellGrid, EveryCoordinateHasACellInTheGrid) {
  // Positions are in [0, 1) by the integration's wrap; whatever else comes
  // in (a rounding of s * n, a negative or huge value, NaN) still names a cell.
  CellGrid g;
  g.resize(7);
  for (const double s : {0.0, 0.5, std::nextafter(1.0, 0.0), 1.0, 3.5, -1e-300, -0.2, -5.0, 1e300, -1e300,
                         std::numeric_limits<double>::quiet_NaN()}) {
    EXPECT_GE(g.cell_of(s), 0) << s;
    EXPECT_LT(g.cell_of(s), g.n) << s;
  }
  EXPECT_EQ(g.cell_of(std::nextafter(1.0, 0.0)), 6);
  EXPECT_EQ(g.cell_of(0.5), 3);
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

// Shares of the particles among a team: whole windows, equal at first, then
// in proportion to each thread's measured speed; every particle in exactly
// one share; and a team larger than the windows leaves threads empty.
TEST(Shares, FollowTheThreadsMeasuredSpeedsInWholeWindows) {
  const Profile profile = reduced_profile({"scene.particles=2000"});
  State st = prepare(profile);
  const double L = st.box_length(profile.dt());
  CellGrid grid;
  NeighbourList list;
  Decomposition threads;
  const auto build = [&](int team, const std::vector<double>* busy) {
#pragma omp parallel num_threads(team)
    rebuild_neighbours(st.particles, L, 0.1, grid, list, threads, true, busy);
  };
  const std::size_t n = st.particles.size(), window = NeighbourList::kWindow;
  build(2, nullptr);
  ASSERT_EQ(threads.share, (std::vector<std::size_t>{0, 1024, n}));  // 32 windows: 16 each
  const std::vector<double> busy{1.0, 3.0};                          // thread 1 three times slower
  build(2, &busy);
  ASSERT_EQ(threads.share.size(), 3u);
  EXPECT_EQ(threads.share[1] % window, 0u);
  EXPECT_NEAR(static_cast<double>(threads.share[1]) / n, 0.75, 0.02);
  build(3, &busy);  // another team: equal again (busy is of the old team)
  EXPECT_EQ(threads.share, (std::vector<std::size_t>{0, 704, 1344, n}));  // 32 windows: 11, 10, 11
  st.particles.resize(100);  // two windows for three threads
  build(3, nullptr);
  EXPECT_EQ(threads.share.front(), 0u);
  EXPECT_EQ(threads.share.back(), 100u);
  EXPECT_TRUE(std::is_sorted(threads.share.begin(), threads.share.end()));
}

}  // namespace
}  // namespace jamdem::test
