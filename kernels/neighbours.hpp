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
  // Entries index the records of the thread that owns the block
  // (kernels/packed_particles.hpp): i - share.begin for a particle i of its
  // share, share.size() + g for its ghost g (kernels/decomposition.hpp).
  static constexpr std::uint32_t kLanes = 8;
  static constexpr std::uint32_t kWindow = 64;
  static constexpr std::uint32_t kNoParticle = ~std::uint32_t{0};
  std::vector<std::uint32_t> lane_particle;
  std::vector<std::uint32_t> block_offset;
  std::vector<std::uint32_t> sliced;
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
  // the thread's last, which holds zero. Empty unless `pairs`.
  static constexpr std::uint32_t kPairSign = std::uint32_t{1} << 31;
  bool pairs = false;
  std::vector<std::uint32_t> half_lane_particle;
  std::vector<std::uint32_t> half_block_offset;
  std::vector<std::uint32_t> half_sliced;
  std::vector<std::uint32_t> pair_slot;
  std::vector<std::uint32_t> lane_of, half_lane_of;  // particle i's lane (block kLanes + lane) in each form
  // The half-list entries of a thread's share: its pair forces' slots, and the zero after them.
  std::uint32_t half_entries(ThreadShare mine) const {
    return half_block_offset[mine.last_unit(kLanes)] - half_block_offset[mine.first_unit(kLanes)];
  }
  AlignedVector<double> sx0, sy0, sz0;   // reduced positions at the build
  double box_at_build = 0;
  double skin = 0;         // absolute skin length
  double sigma_min = 0;    // smallest and largest contact distance (d_i + d_j) / 2
  double sigma_max = 0;
  std::int64_t builds = 0;

  std::size_t entries() const { return neighbour.size(); }
  // The margin 2 D may reach before the list can miss a contact (see above).
  double displacement_margin(double L) const;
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
// (list.pairs says whether they were built).
void rebuild_neighbours(Particles& p, double L, double skin, CellGrid& grid, NeighbourList& list,
                        Decomposition& threads, bool half_lists, const std::vector<double>* busy = nullptr);

}  // namespace jamdem
