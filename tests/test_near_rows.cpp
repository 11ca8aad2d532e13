// Near rows (kernels/neighbours.hpp, keep_near): a thick build filtered to
// the pairs within a thin skin keeps every such pair, in list order, drops
// the rest, and gives the force pass the built rows' bits, on every ISA
// path, team and kind of pass.
#include <gtest/gtest.h>

#include <bit>
#include <limits>
#include <string>

#include <omp.h>

#include "kernels/contact_forces.hpp"
#include "kernels/dispatch.hpp"
#include "src/prepare.hpp"
#include "tests/support.hpp"

namespace jamdem::test {
namespace {

// Whether particles i and j lie within `skin` of touching (the reference:
// plain arithmetic, tested far from the edge only).
double gap(const Particles& p, std::size_t i, std::size_t j, double L) {
  const double x = L * minimum_image(p.sx[i] - p.sx[j]), y = L * minimum_image(p.sy[i] - p.sy[j]),
               z = L * minimum_image(p.sz[i] - p.sz[j]);
  return std::sqrt(x * x + y * y + z * z) - 0.5 * (p.diameter[i] + p.diameter[j]);
}

TEST(NearRows, ATeamThatChangesSizeBetweenBlocksGivesTheSameBits) {
  // The thread tuner may change the team between blocks of steps, and a
  // block's first step may find the rows used up: the engine must then
  // build again for the new team, not measure the displacements over the
  // old team's shares (moved_since_build), which may name threads the new
  // team lacks. Blocks of 1-3 steps, the team of 1, 2 or 3 threads
  // changed every 40th block, under fast compression (near rows filtered
  // every few steps), against one thread throughout.
  const Profile profile = reduced_profile({"scene.particles=400", "scene.seed=7", "numerics.skin=0.02"});
  State start = prepare(profile);
  {
    Engine warm{profile, start};
    compress_to(warm, start, 0.60, -0.02);
  }
  const auto run = [&](bool vary) {
    State st = start;
    Engine engine{profile, st};
    strain_from_now(st, engine.dt(), -0.02);
    const int before = omp_get_max_threads();
    for (int block = 0; block < 600; ++block) {
      omp_set_num_threads(vary ? 1 + (block / 40 % 3) : 1);
      engine.run(1 + block % 3, false);
    }
    omp_set_num_threads(before);
    EXPECT_GT(engine.neighbours().near_filters, 10) << "no near rows in use";
    return st.particles;
  };
  const Particles one = run(false), varied = run(true);
  const std::vector<std::uint32_t> index = varied.index_of_id();
  for (std::size_t i = 0; i < one.size(); ++i) {
    const std::size_t j = index[one.id[i]];
    ASSERT_EQ(std::bit_cast<std::uint64_t>(one.sx[i]), std::bit_cast<std::uint64_t>(varied.sx[j])) << one.id[i];
    ASSERT_EQ(std::bit_cast<std::uint64_t>(one.dsz[i]), std::bit_cast<std::uint64_t>(varied.dsz[j])) << one.id[i];
  }
}

TEST(NearRows, KeepEveryPairWithinTheirSkinInListOrderAndTheBuiltRowsBits) {
  const Profile profile = reduced_profile({"scene.particles=400", "scene.seed=7"});
  State st = prepare(profile);
  Engine engine{profile, st};
  compress_to(engine, st, 0.66, -0.02);
  for (int k = 0; k < 50; ++k) engine.advance(false);  // moving: dashpots at work
  const double d = profile.scene.mean_diameter, built_skin = 0.4 * d, near_skin = 0.05 * d;
  const double L = st.box_length(engine.dt()), dt = engine.dt();
  const IsaPath& chosen = active_isa();
  for (const IsaPath& path : isa_paths()) {
    if (!missing_instructions(path).empty()) continue;
    use_isa(path);
    for (int team = 1; team <= 3; ++team)
      for (const bool pairs : {false, true}) {
        SCOPED_TRACE(std::string(path.name) + ", " + std::to_string(team) + " threads" + (pairs ? ", pair forces" : ""));
        Particles p = st.particles;
        CellGrid grid;
        NeighbourList list;
        Decomposition threads;
        PackedParticles packed;
        AlignedVector<double> fx, fy, fz;
        std::vector<std::vector<std::uint32_t>> rows(p.size());  // each particle's near entries (particles)
#pragma omp parallel num_threads(team)
        {
          rebuild_neighbours(p, L, built_skin, grid, list, threads, pairs);
          packed.resize(p, threads, 0);
          const ForcePass pass{.prefetch = false, .pairs = pairs};
          compute_contact_forces(packed, p, list, threads, engine.law(), L, dt, nullptr, pass);
#pragma omp barrier
#pragma omp single
          fx = p.fx, fy = p.fy, fz = p.fz;
          keep_near(packed, p, L, near_skin, list, threads);
          const ThreadShare mine = threads.this_thread();
          if (pairs) {  // what the built rows' pass left in the pair slots may not stand in for a pair left out
            const std::size_t slots = list.half_entries(mine) + std::size_t{1};
            std::fill_n(packed.pair_forces_of_mine(slots), 4 * slots, std::numeric_limits<double>::quiet_NaN());
          }
          compute_contact_forces(packed, p, list, threads, engine.law(), L, dt, nullptr, pass);
          // Each thread reads its blocks' near entries back as particles.
          const auto& ghosts = threads.ghosts[static_cast<std::size_t>(omp_get_thread_num())];
          for (std::size_t b = mine.first_unit(NeighbourList::kLanes); b < mine.last_unit(NeighbourList::kLanes); ++b)
            for (std::uint32_t l = 0; l < NeighbourList::kLanes; ++l) {
              const std::uint32_t i = list.lane_particle[b * NeighbourList::kLanes + l];
              if (i == NeighbourList::kNoParticle) continue;
              for (std::uint32_t e = list.block_offset[b] + l; e < list.row_end[b]; e += NeighbourList::kLanes) {
                const std::uint32_t r = list.sliced[e] / Record::kFields;
                const std::size_t j = r < mine.size() ? mine.begin + r : ghosts[r - mine.size()];
                if (j != i) rows[i].push_back(static_cast<std::uint32_t>(j));  // else padding
              }
            }
        }
        ASSERT_EQ(list.skin, near_skin);
        ASSERT_EQ(list.built_skin, built_skin);
        std::size_t built = 0, kept = 0;
        for (std::size_t i = 0; i < p.size(); ++i) {
          // The built list's entries within the near skin, in its (id) order;
          // pairs within a hair of the edge may go either way.
          std::vector<std::uint32_t> expected;
          std::size_t at = 0;
          for (std::uint32_t e = list.offset[i]; e < list.offset[i + 1]; ++e) {
            const std::uint32_t j = list.neighbour[e];
            const double g = gap(p, i, j, L);
            if (std::abs(g - near_skin) < 1e-9 * d) {
              at += at < rows[i].size() && rows[i][at] == j;
              continue;
            }
            if (g >= near_skin) continue;
            ASSERT_LT(at, rows[i].size()) << "particle " << i << " lost neighbour " << j;
            ASSERT_EQ(rows[i][at++], j) << "particle " << i << ": near entries out of list order";
          }
          ASSERT_EQ(at, rows[i].size()) << "particle " << i << " kept a pair beyond the near skin";
          built += list.offset[i + 1] - list.offset[i], kept += rows[i].size();
          ASSERT_EQ(std::bit_cast<std::uint64_t>(p.fx[i]), std::bit_cast<std::uint64_t>(fx[i])) << "particle " << i;
          ASSERT_EQ(std::bit_cast<std::uint64_t>(p.fy[i]), std::bit_cast<std::uint64_t>(fy[i])) << "particle " << i;
          ASSERT_EQ(std::bit_cast<std::uint64_t>(p.fz[i]), std::bit_cast<std::uint64_t>(fz[i])) << "particle " << i;
        }
        EXPECT_LT(kept, built * 3 / 4) << "the near rows dropped too few pairs to test";
        EXPECT_GT(kept, p.size() * 4) << "too few contacts checked";
        std::size_t near_entries = 0, built_entries = 0;
        for (std::size_t b = 0; b + 1 < list.block_offset.size(); ++b) {
          ASSERT_LE(list.row_end[b], list.block_offset[b + 1]);
          near_entries += list.row_end[b] - list.block_offset[b];
          built_entries += list.block_offset[b + 1] - list.block_offset[b];
        }
        EXPECT_LT(near_entries, built_entries * 3 / 4) << "the force pass's rows did not shrink";
        if (pairs) {  // and so did the pair forces' half rows
          std::size_t near_half = 0, built_half = 0;
          for (std::size_t b = 0; b + 1 < list.half_block_offset.size(); ++b) {
            ASSERT_LE(list.half_row_begin[b], list.half_block_offset[b]);
            near_half += list.half_row_end[b] - list.half_row_begin[b];
            built_half += list.half_block_offset[b + 1] - list.half_block_offset[b];
          }
          EXPECT_LT(near_half, built_half * 3 / 4) << "the pair forces' rows did not shrink";
          EXPECT_GT(near_half, near_entries / 3) << "fewer pairs than half the near entries";
        }
      }
  }
  use_isa(chosen);
}

}  // namespace
}  // namespace jamdem::test
