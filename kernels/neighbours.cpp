#include "kernels/neighbours.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <omp.h>

#include "kernels/candidates.hpp"
#include "kernels/dispatch.hpp"

namespace jamdem {

namespace {

// The margin of a list of skin `skin` built at box side `box` (see neighbours.hpp).
double margin(double L, double box, double skin, double sigma_min, double sigma_max) {
  const double lambda = L / box;
  const double sigma = lambda < 1 ? sigma_max : sigma_min;
  return lambda * skin + (lambda - 1) * sigma;
}

}  // namespace

double NeighbourList::displacement_margin(double L) const {
  return margin(L, box_at_build, skin, sigma_min, sigma_max);
}

double NeighbourList::built_margin_left(double L, double moved) const {
  return margin(L, built_box, built_skin, sigma_min, sigma_max) - 2 * moved;
}

void sort_by_id(std::uint64_t* keys, std::size_t count, std::uint32_t* found) {
  std::sort(keys, keys + count);
  for (std::size_t k = 0; k < count; ++k) found[k] = static_cast<std::uint32_t>(keys[k]);
}

namespace {

// The candidates of the particles of particle i's cell, in a fixed order:
// every particle in the 27 cells around it (all particles when the grid is
// too small), i included. Particles are sorted by cell, so each cell's are
// one run of indices, and the particles of a cell share their candidates.
void gather_candidates(const Particles& p, const CellGrid& grid, std::size_t i, Candidates& out) {
  out.count = 0;
  if (grid.n < 3) return out.add_run(p, 0, static_cast<std::uint32_t>(p.size()));
  const int g = grid.n;
  const int cx = grid.cell_of(p.sx[i]), cy = grid.cell_of(p.sy[i]), cz = grid.cell_of(p.sz[i]);
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const int x = (cx + dx + g) % g, y = (cy + dy + g) % g, z = (cz + dz + g) % g;
        const std::uint32_t r = grid.morton_rank[(static_cast<std::size_t>(z) * g + y) * g + x];
        out.add_run(p, grid.cell_start[r], grid.cell_start[r + 1]);
      }
}

// The phases of a build, each a team function (every thread calls it; it
// ends with the team in step where the next phase reads what other threads
// wrote). A thread works on its own share throughout.

// Phase 1: the list's contact distances, the cell grid, the particles in
// Morton order, and the team's shares of them.
void sort_and_share(Particles& p, double L, double skin, CellGrid& grid, NeighbourList& list, Decomposition& threads,
                    std::size_t team, bool half_lists, const std::vector<double>* busy) {
  // The caller's threads have all read the list's margin before the single
  // below rewrites the list, and read p's size only after it has reordered p:
  // a thread reading a vector in the middle of its swap got a torn size and
  // ran past the end (a rare segfault on two threads).
#pragma omp barrier
#pragma omp single
  {
    const auto [dmin, dmax] = std::minmax_element(p.diameter.begin(), p.diameter.end());
    list.sigma_min = *dmin;
    list.sigma_max = *dmax;
    list.skin = skin;
    list.pairs = half_lists;
    grid.resize(CellGrid::cells_per_axis(L, list.sigma_max + skin));
    grid.order = morton_order(p, grid);
    if (grid.reordered.size() != p.size()) grid.reordered.resize(p.size());
    threads.share = split_shares(p.size(), team, NeighbourList::kWindow, threads, busy);
  }
  // Each thread moves its new share into place, so that the share's lines
  // are in its own cache for the rest of the build. (On one thread for the
  // team, the reorder took 0.36 ms per build at N = 27000 alone, 0.72 ms on
  // two threads, where half the lines came from the other core.)
  const ThreadShare mine = threads.this_thread();
  p.reorder_into(grid.order, grid.reordered, mine.begin, mine.end);
#pragma omp barrier
#pragma omp single
  {
    p.swap(grid.reordered);
    fill_cell_starts(p, grid);
    list.offset.assign(p.size() + 1, 0);
  }
}

// Phase 2: the lists in CSR form. One pass over the candidates: each thread
// lists its share's particles into its buffer, then copies it into place
// once the offsets are known. (Two passes, count then fill, checked every
// candidate twice.)
void list_in_rows(const Particles& p, double L, double skin, const CellGrid& grid, NeighbourList& list,
                  ThreadShare mine) {
  thread_local std::vector<std::uint32_t> found;  // the share's lists, [0, used)
  thread_local Candidates candidates;
  thread_local std::vector<std::uint64_t> keys;  // one particle's, for the distance test
  std::size_t used = 0;
  const auto neighbours_in_range = active_isa().kernels->neighbours_in_range;  // the distance test, vectorised
  std::uint32_t candidates_of = NeighbourList::kNoParticle;  // the cell whose candidates those are
  for (std::size_t i = mine.begin; i < mine.end; ++i) {
    const std::uint32_t cell = grid.rank_of(p.sx[i], p.sy[i], p.sz[i]);
    if (cell != candidates_of) {
      gather_candidates(p, grid, i, candidates), candidates_of = cell;
      keys.resize(std::max(keys.size(), candidates.count + NeighbourList::kLanes));
    }
    // Room for every candidate, grown (and zero-filled) only now and then.
    if (found.size() < used + candidates.count) found.resize(2 * (used + candidates.count));
    // Neighbours in id order: the force sum then runs over i's contacts in an
    // order fixed by the ids alone, whenever and with whatever skin the list
    // was built (pairs in the skin add exact zeros).
    const std::size_t count = neighbours_in_range(p, i, candidates, L, skin, keys.data(), found.data() + used);
    used += count;
    list.offset[i + 1] = static_cast<std::uint32_t>(count);
  }
#pragma omp barrier
#pragma omp single
  {
    std::partial_sum(list.offset.begin(), list.offset.end(), list.offset.begin());
    list.neighbour.resize(list.offset[p.size()]);
  }
  std::copy(found.begin(), found.begin() + static_cast<std::ptrdiff_t>(used),
            list.neighbour.begin() + list.offset[mine.begin]);
#pragma omp barrier
}

// Phase 3: the sliced-ELL copy of the share's windows (see neighbours.hpp)
// of lists of length(i) entries, which fill(i, out) writes to out[0],
// out[kLanes], ...; lane_of[i]: particle i's lane.
template <class Length, class Fill>
void slice_windows(std::size_t n, ThreadShare mine, Length length, Fill fill, std::vector<std::uint32_t>& lane_particle,
                   std::vector<std::uint32_t>& block_offset, std::vector<std::uint32_t>& sliced,
                   std::vector<std::uint32_t>& lane_of) {
  constexpr std::uint32_t kLanes = NeighbourList::kLanes, kWindow = NeighbourList::kWindow;
  const std::size_t blocks = (n + kLanes - 1) / kLanes;
#pragma omp single
  {
    lane_particle.assign(blocks * kLanes, NeighbourList::kNoParticle);
    block_offset.assign(blocks + 1, 0);
    lane_of.resize(n);
  }
  for (std::size_t w = mine.first_unit(kWindow); w < mine.last_unit(kWindow); ++w) {
    const std::size_t window_begin = w * kWindow, window_end = std::min(n, window_begin + kWindow);
    std::uint32_t* lanes = lane_particle.data() + window_begin;
    std::iota(lanes, lanes + (window_end - window_begin), static_cast<std::uint32_t>(window_begin));
    std::stable_sort(lanes, lanes + (window_end - window_begin),
                     [&](std::uint32_t a, std::uint32_t b) { return length(a) > length(b); });
    for (std::size_t k = window_begin; k < window_end; ++k) lane_of[lane_particle[k]] = static_cast<std::uint32_t>(k);
    for (std::size_t b = window_begin / kLanes; b * kLanes < window_end; ++b)
      block_offset[b + 1] = length(lane_particle[b * kLanes]) * kLanes;  // the block's longest list
  }
#pragma omp barrier
#pragma omp single
  {
    std::partial_sum(block_offset.begin(), block_offset.end(), block_offset.begin());
    sliced.resize(block_offset[blocks]);
  }
  for (std::size_t b = mine.first_unit(kLanes); b < mine.last_unit(kLanes); ++b) {
    const std::uint32_t rows = (block_offset[b + 1] - block_offset[b]) / kLanes;
    const std::uint32_t longest = lane_particle[b * kLanes];  // lane 0: always a particle
    for (std::uint32_t l = 0; l < kLanes; ++l) {
      const std::uint32_t i = lane_particle[b * kLanes + l];
      const bool real = i != NeighbourList::kNoParticle;
      std::uint32_t* out = sliced.data() + block_offset[b] + l;
      for (std::uint32_t r = real ? fill(i, out) : 0; r < rows; ++r) out[r * kLanes] = real ? i : longest;
    }
  }
}

void slice_full_windows(std::size_t n, NeighbourList& list, ThreadShare mine) {
  slice_windows(
      n, mine, [&](std::uint32_t i) { return list.offset[i + 1] - list.offset[i]; },
      [&](std::uint32_t i, std::uint32_t* out) {
        const std::uint32_t count = list.offset[i + 1] - list.offset[i];
        for (std::uint32_t r = 0; r < count; ++r) out[r * NeighbourList::kLanes] = list.neighbour[list.offset[i] + r];
        return count;
      },
      list.lane_particle, list.block_offset, list.sliced, list.lane_of);
}

// Phase 3b, for the pair-force kernels: the half lists in sliced-ELL form,
// then each entry's pair slot. Particle i writes the slots of each of its
// half-list pairs: its own entry's, and for j of its share j's entry of i,
// found in j's list (a dozen entries: a scan beat a binary search by id).
// Every entry of sliced is then written once, by the thread that owns it;
// the padding keeps the zero slot. The share's half entries are first
// compacted, each with its place in its full list, without a branch on
// which pairs they are (half of them, at random), and the scan has no
// branch a step: with branches the phase took 5.9 ms at N = 27000 on one
// Zen 5 thread, without them 3.3 (bench/README.md, step 26).
void slice_pairs(std::size_t n, NeighbourList& list, ThreadShare mine) {
  constexpr std::uint32_t kLanes = NeighbourList::kLanes;
  // i's half list: the j > i of its share, and all its ghosts (whose owner
  // computes the same pair for j: a thread reads only the pair forces it
  // wrote; neighbours.hpp)
  const auto in_half = [&](std::size_t i, std::uint32_t j) { return (j > i) | (j < mine.begin); };
  thread_local std::vector<std::uint32_t> half_start, half_j, half_at;  // the share's, particle by particle
  half_start.resize(mine.size() + 1);
  const std::uint32_t share_entries = list.offset[mine.end] - list.offset[mine.begin];
  half_j.resize(share_entries + 1), half_at.resize(share_entries + 1);  // one to spare: written, not kept
  std::uint32_t h = 0;
  for (std::size_t i = mine.begin; i < mine.end; ++i) {
    half_start[i - mine.begin] = h;
    for (std::uint32_t e = list.offset[i]; e < list.offset[i + 1]; ++e) {
      const std::uint32_t j = list.neighbour[e];
      half_j[h] = j, half_at[h] = e - list.offset[i];
      h += in_half(i, j);
    }
  }
  half_start[mine.size()] = h;
  const auto half_of = [&](std::uint32_t i) { return half_start[i - mine.begin]; };
  slice_windows(
      n, mine, [&](std::uint32_t i) { return half_of(i + 1) - half_of(i); },
      [&](std::uint32_t i, std::uint32_t* out) {
        for (std::uint32_t k = half_of(i); k < half_of(i + 1); ++k) out[(k - half_of(i)) * kLanes] = half_j[k];
        return half_of(i + 1) - half_of(i);
      },
      list.half_lane_particle, list.half_block_offset, list.half_sliced, list.half_lane_of);
#pragma omp single
  list.pair_slot.resize(list.sliced.size());
  const std::uint32_t first_slot = list.half_block_offset[mine.first_unit(kLanes)];
  std::fill(list.pair_slot.begin() + list.block_offset[mine.first_unit(kLanes)],
            list.pair_slot.begin() + list.block_offset[mine.last_unit(kLanes)], list.half_entries(mine));
  const auto entry = [&](const std::vector<std::uint32_t>& block_offset, std::uint32_t lane, std::uint32_t row) {
    return block_offset[lane / kLanes] + row * kLanes + lane % kLanes;
  };
  for (auto i = static_cast<std::uint32_t>(mine.begin); i < mine.end; ++i) {
    const std::uint32_t half_lane = list.half_lane_of[i], lane = list.lane_of[i];
    for (std::uint32_t k = half_of(i); k < half_of(i + 1); ++k) {
      const std::uint32_t slot = entry(list.half_block_offset, half_lane, k - half_of(i)) - first_slot;
      list.pair_slot[entry(list.block_offset, lane, half_at[k])] = slot;
      const std::uint32_t j = half_j[k];
      if (j < mine.begin || j >= mine.end) continue;  // a ghost: its owner has its own slot for the pair
      const std::uint32_t* begin = list.neighbour.data() + list.offset[j];
      const std::uint32_t length = list.offset[j + 1] - list.offset[j];
      std::uint32_t at = 0;  // where i is in j's list, without a branch a step
      for (std::uint32_t r = 0; r < length; ++r) at = begin[r] == i ? r : at;
      list.pair_slot[entry(list.block_offset, list.lane_of[j], at)] = slot | NeighbourList::kPairSign;
    }
  }
}

// Phase 4: the share's sliced entries into this thread's record offsets,
// collecting its ghosts in the order they first appear.
void remap_to_records(std::size_t n, std::size_t team, NeighbourList& list, Decomposition& threads, ThreadShare mine) {
  constexpr std::uint32_t kLanes = NeighbourList::kLanes;
#pragma omp single
  threads.ghosts.assign(team, {});
  std::vector<std::uint32_t>& ghosts = threads.ghosts[static_cast<std::size_t>(omp_get_thread_num())];
  thread_local std::vector<std::uint32_t> slot;  // particle -> its ghost slot + 1 (0: none yet); zero between builds
  slot.resize(n);
  const std::size_t first_block = mine.first_unit(kLanes), last_block = mine.last_unit(kLanes);
  for (std::uint32_t e = list.block_offset[first_block]; e < list.block_offset[last_block]; ++e) {
    const std::uint32_t j = list.sliced[e];
    if (j >= mine.begin && j < mine.end) {
      list.sliced[e] = static_cast<std::uint32_t>(Record::kFields * (j - mine.begin));
      continue;
    }
    if (slot[j] == 0) {
      ghosts.push_back(j);
      slot[j] = static_cast<std::uint32_t>(ghosts.size());
    }
    list.sliced[e] = static_cast<std::uint32_t>(Record::kFields * (mine.size() + slot[j] - 1));
  }
  if (list.pairs)  // every half-list entry is some full-list entry: its ghost has its slot
    for (std::uint32_t e = list.half_block_offset[first_block]; e < list.half_block_offset[last_block]; ++e) {
      const std::uint32_t j = list.half_sliced[e];
      list.half_sliced[e] = static_cast<std::uint32_t>(
          Record::kFields * (j >= mine.begin && j < mine.end ? j - mine.begin : mine.size() + slot[j] - 1));
    }
  for (std::uint32_t j : ghosts) slot[j] = 0;  // (zeroing all n entries was O(n) per thread)
#pragma omp barrier
}

// Phase 6: what the rebuild rule measures from (the positions now, for the
// rows in use and for the build), every row in use, and a copy of the rows
// for keep_near to filter from. Sized by one thread (only a growth is
// zero-filled), copied by each for its share.
void keep_built_rows(const Particles& p, NeighbourList& list, ThreadShare mine) {
  constexpr std::uint32_t kLanes = NeighbourList::kLanes;
#pragma omp single
  {
    for (auto* a : {&list.sx0, &list.sy0, &list.sz0, &list.built_sx0, &list.built_sy0, &list.built_sz0})
      a->resize(p.size());
    list.row_end.resize(list.block_offset.size() - 1);
    list.built_sliced.resize(list.sliced.size());
    list.built_pair_slot.resize(list.pair_slot.size());
    list.built_lane_particle.resize(list.lane_particle.size());
    if (list.pairs) {
      list.half_row_begin.resize(list.half_block_offset.size() - 1);
      list.half_row_end.resize(list.half_block_offset.size() - 1);
      list.built_half_sliced.resize(list.half_sliced.size());
      list.built_half_lane_particle.resize(list.half_lane_particle.size());
    }
  }
  const auto copy = [](const auto& from, auto& to, std::size_t a, std::size_t b) {
    std::copy(from.begin() + a, from.begin() + b, to.begin() + a);
  };
  for (const auto& [from, to] : {std::pair{&p.sx, &list.sx0}, {&p.sy, &list.sy0}, {&p.sz, &list.sz0},
                                 {&p.sx, &list.built_sx0}, {&p.sy, &list.built_sy0}, {&p.sz, &list.built_sz0}})
    copy(*from, *to, mine.begin, mine.end);
  const std::size_t first = mine.first_unit(kLanes), last = mine.last_unit(kLanes);
  std::copy(list.block_offset.begin() + first + 1, list.block_offset.begin() + last + 1, list.row_end.begin() + first);
  copy(list.sliced, list.built_sliced, list.block_offset[first], list.block_offset[last]);
  copy(list.lane_particle, list.built_lane_particle, first * kLanes, last * kLanes);
  if (list.pairs) {
    copy(list.pair_slot, list.built_pair_slot, list.block_offset[first], list.block_offset[last]);
    copy(list.half_block_offset, list.half_row_begin, first, last);
    std::copy(list.half_block_offset.begin() + first + 1, list.half_block_offset.begin() + last + 1,
              list.half_row_end.begin() + first);
    copy(list.half_sliced, list.built_half_sliced, list.half_block_offset[first], list.half_block_offset[last]);
    copy(list.half_lane_particle, list.built_half_lane_particle, first * kLanes, last * kLanes);
  }
}

// Phase 7, by one thread: the rest of what the rebuild rule measures from.
void record_build(double L, std::size_t team, NeighbourList& list, Decomposition& threads) {
#pragma omp single
  {
    threads.team = static_cast<int>(team);
    list.box_at_build = L;
    list.built_skin = list.skin;
    list.built_box = L;
    ++list.builds;
  }
}

}  // namespace

double rebuild_neighbours(Particles& p, double L, double skin, CellGrid& grid, NeighbourList& list,
                          Decomposition& threads, bool half_lists, const std::vector<double>* busy) {
  const std::size_t team = static_cast<std::size_t>(omp_get_num_threads());
  sort_and_share(p, L, skin, grid, list, threads, team, half_lists, busy);
  const std::size_t n = p.size();
  const ThreadShare mine = threads.this_thread();
  list_in_rows(p, L, skin, grid, list, mine);
  slice_full_windows(n, list, mine);
  const double start = omp_get_wtime();
  if (list.pairs) slice_pairs(n, list, mine);
  const double half_list_seconds = list.pairs ? omp_get_wtime() - start : 0.0;
  remap_to_records(n, team, list, threads, mine);
  plan_exchange(n, threads);  // phase 5: exports and the ghosts' published records
  keep_built_rows(p, list, mine);
  record_build(L, team, list, threads);
  return half_list_seconds;
}

}  // namespace jamdem
