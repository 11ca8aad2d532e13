// Near rows: a build's sliced rows filtered to the pairs within a thinner
// skin (kernels/neighbours.hpp, keep_near).
#include <algorithm>
#include <cmath>
#include <numeric>

#include <omp.h>

#include "kernels/dispatch.hpp"
#include "kernels/move_helpers.hpp"
#include "kernels/neighbours.hpp"

namespace jamdem {
namespace {

constexpr std::uint32_t kLanes = NeighbourList::kLanes, kWindow = NeighbourList::kWindow;

// order[0 .. lanes): a window's lanes by count[lane], longest first, ties in
// the build's order (a counting sort: std::stable_sort took a third of the
// filter), so that spare lanes (count 0) stay last.
void longest_first(const std::uint32_t* count, std::uint32_t lanes, std::uint32_t* order) {
  thread_local std::vector<std::uint32_t> first_of;
  const std::uint32_t longest = *std::max_element(count, count + lanes);
  first_of.assign(longest + 2, 0);  // by longest - count: where the lanes of each count begin
  for (std::uint32_t k = 0; k < lanes; ++k) ++first_of[longest - count[k] + 1];
  std::partial_sum(first_of.begin(), first_of.end(), first_of.begin());
  for (std::uint32_t k = 0; k < lanes; ++k) order[first_of[longest - count[k]]++] = k;
}

// The half rows of the thread's share (mine) cut to the pairs that its
// near rows name (named[slot] nonzero), each lane's in the build's order,
// sliced again window by window as the build does, the blocks' rows one
// after another from the share's first: a pass's pair forces then fill
// the front of the thread's buffer. renumbered[slot]: each such pair's new slot.
void keep_named_pairs(NeighbourList& list, ThreadShare mine, const std::uint8_t* named, std::uint32_t* renumbered) {
  const std::uint32_t no = NeighbourList::kNoParticle;
  const std::uint32_t first_slot = list.half_block_offset[mine.first_unit(kLanes)];
  thread_local std::vector<std::uint32_t> named_entries;  // a window's (built entries), lane by lane
  std::uint32_t count[kWindow], at[kWindow], order[kWindow];
  std::uint32_t out = first_slot;  // where the next block's rows begin
  for (std::size_t w = mine.first_unit(kWindow); w < mine.last_unit(kWindow); ++w) {
    const std::size_t lane0 = w * kWindow;
    const auto lanes =
        static_cast<std::uint32_t>(std::min<std::size_t>(kWindow, list.half_lane_particle.size() - lane0));
    const std::size_t first_block = lane0 / kLanes, end_block = (lane0 + lanes + kLanes - 1) / kLanes;
    named_entries.resize(list.half_block_offset[end_block] - list.half_block_offset[first_block]);
    std::uint32_t n = 0;
    for (std::uint32_t k = 0; k < lanes; ++k) {
      const std::size_t b = (lane0 + k) / kLanes;
      at[k] = n;
      for (std::uint32_t e = list.half_block_offset[b] + k % kLanes; e < list.half_block_offset[b + 1]; e += kLanes) {
        named_entries[n] = e;
        n += named[e - first_slot] != 0;
      }
      count[k] = n - at[k];
    }
    longest_first(count, lanes, order);
    for (std::uint32_t m = 0; m < lanes; ++m) {
      const std::size_t b = (lane0 + m) / kLanes;
      const std::uint32_t k = order[m], rows = count[order[m - m % kLanes]];  // the block's longest
      const std::uint32_t i = list.built_half_lane_particle[lane0 + k];
      list.half_lane_particle[lane0 + m] = i;
      if (m % kLanes == 0) list.half_row_begin[b] = out, list.half_row_end[b] = out + rows * kLanes;
      // padding as the build's: the particle's own record, lane 0's in a spare lane
      const std::uint32_t lane_0 = list.built_half_lane_particle[lane0 + order[m - m % kLanes]];
      const auto pad = static_cast<std::uint32_t>(Record::kFields * ((i != no ? i : lane_0) - mine.begin));
      for (std::uint32_t r = 0; r < rows; ++r) {
        const std::uint32_t to = list.half_row_begin[b] + r * kLanes + m % kLanes;
        if (r < count[k]) {
          const std::uint32_t e = named_entries[at[k] + r];
          list.half_sliced[to] = list.built_half_sliced[e];
          renumbered[e - first_slot] = to - first_slot;
        } else {
          list.half_sliced[to] = pad;
        }
      }
      if (m % kLanes == kLanes - 1 || m == lanes - 1) out = list.half_row_end[b];
    }
  }
}

}  // namespace

double moved_since_build(const Particles& p, NeighbourList& list, const Decomposition& threads) {
  const ThreadShare mine = threads.this_thread();
  double most = 0;
  for (std::size_t i = mine.begin; i < mine.end; ++i)
    most = std::max(most, moved2_since_build(p.sx[i], p.sy[i], p.sz[i], list.built_sx0[i], list.built_sy0[i],
                                             list.built_sz0[i]));
#pragma omp single
  list.built_moved2.assign(threads.ghosts.size(), 0.0);
  list.built_moved2[static_cast<std::size_t>(omp_get_thread_num())] = most;
#pragma omp barrier
  return std::sqrt(*std::max_element(list.built_moved2.begin(), list.built_moved2.end()));
}

double keep_near(const PackedParticles& packed, const Particles& p, double L, double near_skin,
                 NeighbourList& list, const Decomposition& threads) {
  const ThreadShare mine = threads.this_thread();
  // The pairs' distances now, from the thread's records (what its force pass reads).
  const double* records = packed.records();
  const auto near_masks = active_isa().kernels->near_masks;
  const std::uint32_t zero_slot = list.pairs ? list.half_entries(mine) : 0;
  const std::uint32_t no = NeighbourList::kNoParticle;
  // Window by window, as the build slices them: each particle's near
  // entries, then the window's particles longest near list first, kLanes to
  // a block. A particle keeps no more entries than it had, so the k-th
  // longest near list is no longer than the k-th longest built one, and
  // every block's near rows fit in its built rows.
  thread_local std::vector<std::uint32_t> kept, kept_slot;  // a window's near entries, particle by particle
  thread_local std::vector<std::uint8_t> near;  // a block's rows' masks
  // With half lists: which pair slots the near rows name, and their new numbers.
  thread_local std::vector<std::uint8_t> named;
  thread_local std::vector<std::uint32_t> renumbered;
  if (list.pairs) named.assign(zero_slot + 1, 0), renumbered.resize(zero_slot + 1);
  std::uint32_t count[kWindow], at[kWindow], order[kWindow];
  for (std::size_t w = mine.first_unit(kWindow); w < mine.last_unit(kWindow); ++w) {
    const std::size_t lane0 = w * kWindow, lanes = std::min<std::size_t>(kWindow, list.lane_particle.size() - lane0);
    const std::size_t room = list.block_offset[std::min(list.block_offset.size() - 1, (lane0 + lanes) / kLanes)] -
                             list.block_offset[lane0 / kLanes];
    if (kept.size() < room) kept.resize(room), kept_slot.resize(room), near.resize(room / kLanes);
    std::uint32_t n = 0;
    for (std::size_t b = lane0 / kLanes; b * kLanes < lane0 + lanes; ++b) {
      const std::uint32_t begin = list.block_offset[b], rows = (list.block_offset[b + 1] - begin) / kLanes;
      near_masks(records, list, b, mine.begin, L, near_skin, near.data());
      for (std::uint32_t l = 0; l < kLanes; ++l) {
        const std::uint32_t k = static_cast<std::uint32_t>(b * kLanes + l - lane0);
        at[k] = n, order[k] = k;
        for (std::uint32_t r = 0; r < rows; ++r) {  // written always, kept where near
          const std::uint32_t e = begin + r * kLanes + l;
          kept[n] = list.built_sliced[e];
          if (list.pairs) kept_slot[n] = list.built_pair_slot[e];
          n += (near[r] >> l) & 1u;
        }
        count[k] = n - at[k];
      }
    }
    longest_first(count, static_cast<std::uint32_t>(lanes), order);
    for (std::uint32_t m = 0; m < lanes; ++m) {
      const std::size_t b = (lane0 + m) / kLanes;
      const std::uint32_t k = order[m], rows = count[order[m - m % kLanes]];  // the block's longest
      const std::uint32_t i = list.built_lane_particle[lane0 + k];
      list.lane_particle[lane0 + m] = i;
      // padding as the build's: the particle's own record, lane 0's in a spare lane
      const std::uint32_t pad = static_cast<std::uint32_t>(
          Record::kFields * ((i != no ? i : list.built_lane_particle[lane0 + order[m - m % kLanes]]) - mine.begin));
      const std::size_t out = list.block_offset[b] + m % kLanes;
      for (std::uint32_t r = 0; r < rows; ++r) {
        const bool entry = r < count[k];
        list.sliced[out + r * kLanes] = entry ? kept[at[k] + r] : pad;
        if (list.pairs) {  // and the slot it names is named (the padding's, the zero slot, harmlessly)
          const std::uint32_t slot = entry ? kept_slot[at[k] + r] : zero_slot;
          list.pair_slot[out + r * kLanes] = slot;
          named[slot & ~NeighbourList::kPairSign] = 1;
        }
      }
      if (m % kLanes == 0) list.row_end[b] = list.block_offset[b] + rows * kLanes;
    }
  }
  const double start = omp_get_wtime();
  if (list.pairs) {  // the half rows of the pairs named, and the near rows' slots renumbered to match
    keep_named_pairs(list, mine, named.data(), renumbered.data());
    renumbered[zero_slot] = zero_slot;
    for (std::size_t b = mine.first_unit(kLanes); b < mine.last_unit(kLanes); ++b)
      for (std::uint32_t e = list.block_offset[b]; e < list.row_end[b]; ++e) {
        const std::uint32_t slot = list.pair_slot[e];
        list.pair_slot[e] = renumbered[slot & ~NeighbourList::kPairSign] | (slot & NeighbourList::kPairSign);
      }
  }
  const double half_row_seconds = list.pairs ? omp_get_wtime() - start : 0.0;
  // What the near rows' displacements are measured from: each thread its share's.
  std::copy(p.sx.begin() + mine.begin, p.sx.begin() + mine.end, list.sx0.begin() + mine.begin);
  std::copy(p.sy.begin() + mine.begin, p.sy.begin() + mine.end, list.sy0.begin() + mine.begin);
  std::copy(p.sz.begin() + mine.begin, p.sz.begin() + mine.end, list.sz0.begin() + mine.begin);
  // By one thread, with a barrier to spare: no thread reads them before the step's barrier.
#pragma omp single
  {
    list.skin = near_skin;
    list.box_at_build = L;
    ++list.near_filters;
  }
  return half_row_seconds;
}

}  // namespace jamdem
