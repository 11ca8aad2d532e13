// Compiled once per ISA path (CMakeLists.txt, jamdem_isa_kernels): the
// distance test of a neighbour build (kernels/neighbours.cpp), its one loop
// that vectorises. In the baseline engine it ran scalar, without SSE4.1's
// rounding for the minimum image: a sixth of the step at N = 3375 on AVX2
// (bench/README.md, "Per host"). -ffp-contract=off keeps every path's
// decisions alike; the forces would not change with them anyway (a pair in
// the skin adds an exact zero).
#include <algorithm>

#include "kernels/isa_kernels.hpp"

namespace jamdem::JAMDEM_ISA_NS {

std::size_t keep_within_range(const Particles& p, std::size_t i, const std::uint32_t* candidates, std::size_t count,
                              double L, double skin, std::uint32_t* found) {
  constexpr std::size_t kChunk = 128;  // candidates a pass: the mask of a chunk lives on the stack
  alignas(64) std::uint8_t within[kChunk];
  const double* __restrict sx = p.sx.data();
  const double* __restrict sy = p.sy.data();
  const double* __restrict sz = p.sz.data();
  const double* __restrict diameter = p.diameter.data();
  const double xi = sx[i], yi = sy[i], zi = sz[i], di = diameter[i];
  std::size_t kept = 0;
  for (std::size_t begin = 0; begin < count; begin += kChunk) {
    const std::uint32_t* __restrict c = candidates + begin;
    const std::size_t n = std::min(kChunk, count - begin);
#pragma omp simd
    for (std::size_t k = 0; k < n; ++k) {
      const std::uint32_t j = c[k];
      const double dx = minimum_image(xi - sx[j]);
      const double dy = minimum_image(yi - sy[j]);
      const double dz = minimum_image(zi - sz[j]);
      const double range = 0.5 * (di + diameter[j]) + skin;
      within[k] = (L * L * (dx * dx + dy * dy + dz * dz) < range * range) & (j != i);
    }
    // Branch-free compaction (a branch per candidate, taken about one time
    // in twelve, was slower: bench/README.md, step 16).
    for (std::size_t k = 0; k < n; ++k) {
      found[kept] = c[k];
      kept += within[k];
    }
  }
  return kept;
}

}  // namespace jamdem::JAMDEM_ISA_NS
