// Compiled once per ISA path (CMakeLists.txt, jamdem_isa_kernels): the
// distance test of a neighbour build (kernels/neighbours.cpp), its one loop
// that vectorises, over a cell's candidates in contiguous arrays
// (kernels/candidates.hpp). In the baseline engine it ran scalar, without SSE4.1's
// rounding for the minimum image: a sixth of the step at N = 3375 on AVX2
// (bench/README.md, "Per host"). -ffp-contract=off keeps every path's
// decisions alike; the forces would not change with them anyway (a pair in
// the skin adds an exact zero).
#include <algorithm>

#include "kernels/isa_kernels.hpp"

namespace jamdem::JAMDEM_ISA_NS {

namespace {

constexpr std::size_t kRankSortMax = 64;  // longer lists: sort_by_id

// The candidates' keys within range of particle i, in the candidates' order.
std::size_t keep_within_range(const Particles& p, std::size_t i, const Candidates& candidates, double L, double skin,
                              std::uint64_t* found) {
  constexpr std::size_t kChunk = 128;  // candidates a pass: the mask of a chunk lives on the stack
  alignas(64) std::uint8_t within[kChunk];
  const double* __restrict sx = candidates.sx.data();
  const double* __restrict sy = candidates.sy.data();
  const double* __restrict sz = candidates.sz.data();
  const double* __restrict diameter = candidates.diameter.data();
  const std::uint64_t* __restrict key = candidates.key.data();
  const double xi = p.sx[i], yi = p.sy[i], zi = p.sz[i], di = p.diameter[i];
  const std::uint32_t self = static_cast<std::uint32_t>(i);
  std::size_t kept = 0;
  for (std::size_t begin = 0; begin < candidates.count; begin += kChunk) {
    const std::size_t n = std::min(kChunk, candidates.count - begin);
#pragma omp simd
    for (std::size_t k = begin; k < begin + n; ++k) {
      const double dx = minimum_image(xi - sx[k]);
      const double dy = minimum_image(yi - sy[k]);
      const double dz = minimum_image(zi - sz[k]);
      const double range = 0.5 * (di + diameter[k]) + skin;
      within[k - begin] =
          (L * L * (dx * dx + dy * dy + dz * dz) < range * range) & (static_cast<std::uint32_t>(key[k]) != self);
    }
    // Branch-free compaction (a branch per candidate, taken about one time
    // in twelve, was slower: bench/README.md, step 16).
    for (std::size_t k = 0; k < n; ++k) {
      found[kept] = key[begin + k];
      kept += within[k];
    }
  }
  return kept;
}

}  // namespace

std::size_t neighbours_in_range(const Particles& p, std::size_t i, const Candidates& candidates, double L,
                                double skin, std::uint64_t* keys, std::uint32_t* found) {
  const std::size_t count = keep_within_range(p, i, candidates, L, skin, keys);
  // Sorted by rank: key k goes after the keys less than it (the ids are
  // distinct). Branch-free and vectorised, n^2 / lanes comparisons beat an
  // insertion sort's mispredicted branch per key for the lists a build
  // makes (a dozen to a few dozen).
  if (count > kRankSortMax) return sort_by_id(keys, count, found), count;
  alignas(64) std::uint64_t rank[kRankSortMax];
  for (std::size_t k = 0; k < count; ++k) rank[k] = 0;
  for (std::size_t m = 0; m < count; ++m) {
    const std::uint64_t key = keys[m];
#pragma omp simd
    for (std::size_t k = 0; k < count; ++k) rank[k] += keys[k] > key;
  }
  for (std::size_t k = 0; k < count; ++k) found[rank[k]] = static_cast<std::uint32_t>(keys[k]);
  return count;
}

}  // namespace jamdem::JAMDEM_ISA_NS
