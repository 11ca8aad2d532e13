#pragma once
// Part of the AVX2 and AVX-512 force kernels (kernels/block_forces_avx2.hpp,
// kernels/block_forces_avx512.hpp), in the ISA's namespace: the sums of a
// block's pair forces (kernels/block_forces.hpp, "Pair forces"), each lane
// adding its (x, y, z, 0) slots with one 256-bit load each.
#include <immintrin.h>

#include <cstdint>

#include "kernels/block_forces.hpp"

namespace jamdem::JAMDEM_ISA_NS {
namespace {

// Each lane's sum of its pair forces, in its list order, into p.fx, p.fy, p.fz.
void sum_pair_forces(const NeighbourList& list, std::size_t b, const double* pair_force, Particles& p) {
  constexpr std::uint32_t kLanes = NeighbourList::kLanes;
  const std::uint32_t* lane = list.lane_particle.data() + b * kLanes;
  const std::uint32_t* slot = list.pair_slot.data();
  __m256d sum[kLanes];
  for (auto& s : sum) s = _mm256_setzero_pd();
  for (std::uint32_t e = list.block_offset[b]; e < list.row_end[b]; e += kLanes)
    for (std::uint32_t l = 0; l < kLanes; ++l) {
      const std::uint32_t s = slot[e + l];
      const __m256d negate = _mm256_castsi256_pd(_mm256_set1_epi64x(static_cast<long long>(std::uint64_t{s >> 31} << 63)));
      const __m256d f = _mm256_load_pd(pair_force + 4 * std::size_t{s & ~NeighbourList::kPairSign});
      sum[l] = _mm256_add_pd(sum[l], _mm256_xor_pd(f, negate));
    }
  alignas(32) double xyz[4];
  for (std::uint32_t l = 0; l < kLanes && lane[l] != NeighbourList::kNoParticle; ++l) {
    _mm256_store_pd(xyz, sum[l]);
    p.fx[lane[l]] = xyz[0];
    p.fy[lane[l]] = xyz[1];
    p.fz[lane[l]] = xyz[2];
  }
}

}  // namespace
}  // namespace jamdem::JAMDEM_ISA_NS
