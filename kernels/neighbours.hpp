#pragma once
// Full (both-way) Verlet neighbour lists with a skin, in CSR form.
//
// Each particle's list holds every j whose surface gap was below `skin` at
// the build: r_ij < sigma_ij + skin, sigma_ij = (d_i + d_j) / 2, sorted by
// id. Full lists let every particle sum its own force with no write conflicts
// between threads, in the id order of its contacts: forces are then the same
// bits for any thread count, skin, rebuild cadence or memory order.
//
// Rebuild rule under isotropic strain (derivation). Let the list be built at
// box side L_b and let lambda = L / L_b now. A pair left out had
// L_b |s_ij(b)| >= sigma + skin. With D the largest non-affine displacement
// since the build, measured at the current scale (D = max_i L |s_i - s_i(b)|),
//   r_ij = L |s_ij| >= lambda L_b |s_ij(b)| - 2 D >= lambda (sigma + skin) - 2 D.
// The pair cannot touch (r_ij >= sigma) while
//   2 D <= lambda skin + (lambda - 1) sigma,
// whose worst case is the largest sigma under compression (lambda < 1) and
// the smallest under expansion. So the list stays exact until 2 D exceeds
// that margin; compression eats the skin at a rate sigma_max |d lambda|.
#include <cstdint>
#include <vector>

#include "kernels/cells.hpp"
#include "kernels/decomposition.hpp"
#include "kernels/packed_particles.hpp"
#include "kernels/particles.hpp"

namespace jamdem {

struct NeighbourList {
  std::vector<std::uint32_t> offset;     // particle i's neighbours: [offset[i], offset[i+1])
  std::vector<std::uint32_t> neighbour;  // neighbour indices (current particle order)
  // The same lists in sliced-ELL form for the SIMD force loop (SELL-C-sigma):
  // within each window of kWindow Morton-consecutive particles, particles are
  // taken longest list first, kLanes to a block, so a block's lists are of
  // nearly equal length. lane_particle[b * kLanes + l] is the particle in
  // lane l of block b (kNoParticle past the end); block b holds rows
  // [block_offset[b], block_offset[b+1]) of kLanes entries, row k the k-th
  // neighbour of each lane's particle, padded with the particle itself
  // (r = 0 adds nothing). Each particle's sum order is still its list order.
  // The force pass runs over rows [block_offset[b], row_end[b]): all of
  // them as built, the near rows' after keep_near (below).
  // Entries are offsets into the records of the thread that owns the block
  // (kernels/packed_particles.hpp), in doubles: Record::kFields times the
  // record's index, i - share.begin for a particle i of its share,
  // share.size() + g for its ghost g (kernels/decomposition.hpp). (An index
  // took a shift per lane before each load: 2.5% of the force pass.)
  static constexpr std::uint32_t kLanes = 8;
  static constexpr std::uint32_t kWindow = 64;
  static constexpr std::uint32_t kNoParticle = ~std::uint32_t{0};
  std::vector<std::uint32_t> lane_particle;
  std::vector<std::uint32_t> block_offset;
  std::vector<std::uint32_t> sliced;
  std::vector<std::uint32_t> row_end;
  // Each pair once, for the kernels that compute a pair's force once and
  // give it to both particles (kernels/block_forces.hpp, "Pair
  // forces"): particle i's half list holds the j of
  // its list that lie in its thread's share with j > i, and its ghosts, in
  // its list's order, in the same sliced-ELL form (half_*: the same windows
  // and blocks, each window sorted by half-list length), its entries record
  // indices as sliced's. A pair across two shares is in both threads' half
  // lists, so that a thread reads only pair forces it wrote: a cache line
  // written by another core costs hundreds of nanoseconds to read
  // (decomposition.hpp). pair_slot[e], for each entry e of sliced: the slot
  // of the entry's pair force in its thread's buffer, the position in
  // half_sliced of the pair's entry less the thread's first, with kPairSign
  // set where the force on this particle is that pair force negated (the
  // pair's entry is in j's half list); padding entries name the slot after
  // the thread's last, which holds zero. The pair kernels run over half
  // block b's rows [half_row_begin[b], half_row_end[b]): its built rows
  // [half_block_offset[b], half_block_offset[b + 1]) as built; after
  // keep_near, the rows of the pairs some near row names, sliced again and
  // packed to the front of the thread's (their slots renumbered to match).
  // Empty unless `pairs`.
  static constexpr std::uint32_t kPairSign = std::uint32_t{1} << 31;
  bool pairs = false;
  std::vector<std::uint32_t> half_lane_particle;
  std::vector<std::uint32_t> half_block_offset;
  std::vector<std::uint32_t> half_sliced;
  std::vector<std::uint32_t> half_row_begin, half_row_end;
  std::vector<std::uint32_t> pair_slot;
  std::vector<std::uint32_t> lane_of, half_lane_of;  // particle i's lane (block kLanes + lane) in each form
  // The half-list entries of a thread's share: its pair forces' slots, and the zero after them.
  std::uint32_t half_entries(ThreadShare mine) const {
    return half_block_offset[mine.last_unit(kLanes)] - half_block_offset[mine.first_unit(kLanes)];
  }
  // The rows in use (as built, or near rows): reduced positions, box side
  // and absolute skin length when they were made.
  AlignedVector<double> sx0, sy0, sz0;
  double box_at_build = 0;
  double skin = 0;
  // Near rows (keep_near): the build's sliced rows, pair slots, lanes and
  // half rows, to filter from again; the build's reduced positions, skin
  // and box side; moved_since_build's per-thread maxima.
  std::vector<std::uint32_t> built_sliced, built_pair_slot, built_lane_particle;
  std::vector<std::uint32_t> built_half_sliced, built_half_lane_particle;
  AlignedVector<double> built_sx0, built_sy0, built_sz0;
  double built_skin = 0, built_box = 0;
  std::vector<double> built_moved2;
  std::int64_t near_filters = 0;  // keep_near's calls on this list, as builds counts rebuilds
  double sigma_min = 0;    // smallest and largest contact distance (d_i + d_j) / 2
  double sigma_max = 0;
  std::int64_t builds = 0;

  std::size_t entries() const { return neighbour.size(); }
  // The margin 2 D may reach before the rows in use can miss a contact (see above).
  double displacement_margin(double L) const;
  // What the build's margin has left with D = moved_since_build: the
  // thickest skin keep_near may filter with now.
  double built_margin_left(double L, double moved) const;
};

// Sort the particles into Morton order of the cell grid, split them among
// the team (`threads`: shares, ghosts and exports), then build the list.
// Systems too small for three cells per axis are listed by brute force. The
// box must exceed twice the largest interaction range (the caller checks).
// A team function: call it from every thread of a parallel region (or from
// serial code, for one thread); it ends with the team in step. The force and
// integration passes must then run on the same team.
//
// The shares are equal, unless `busy` gives each thread's compute time since
// the last build by the same team (split_shares). Which thread computes a
// particle changes no bit of any result. With `half_lists`, where the ISA
// path has pair forces, also the half lists and pair slots they need
// (list.pairs says whether they were built). Gives the seconds the calling
// thread spent on the half lists (what only pair forces need).
double rebuild_neighbours(Particles& p, double L, double skin, CellGrid& grid, NeighbourList& list,
                          Decomposition& threads, bool half_lists, const std::vector<double>* busy = nullptr);

// Near rows: the built rows' entries whose pairs now lie within
// near_skin, kept in their order, each block's rows as long as its
// longest lane's (kernels/near_rows.cpp). A pair left out cannot touch
// before the near rows are used up, so the force sums are the built
// rows' bits for a fraction of their entries: where a few fast particles
// use up the skin in tens of steps, a thick build lasts and the force
// pass runs over thin rows, filtered again as often as they are used up
// (src/skin_rule.hpp). near_skin must not exceed built_margin_left(L,
// moved_since_build(...)). The distances are the calling thread's records'
// in `packed`, refreshed as for the force pass (PackedParticles::refresh);
// p's positions become what the near rows' displacements are measured
// from. With half lists, the half rows keep the pairs that some near row
// names, so that pair forces, too, run over thin rows; keep_near gives the
// seconds the calling thread spent on those. Team functions, by
// the team that built the list; each thread filters its own blocks.
double keep_near(const PackedParticles& packed, const Particles& p, double L, double near_skin,
                 NeighbourList& list, const Decomposition& threads);
// The largest reduced displacement since the build, max_i |s_i - s_i(build)|
// (times L: the build's D), every thread the same.
double moved_since_build(const Particles& p, NeighbourList& list, const Decomposition& threads);

}  // namespace jamdem
