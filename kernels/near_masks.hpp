#pragma once
// Part of kernels/contact_forces.cpp, compiled once per ISA path: the
// distance test of near rows (kernels/neighbours.hpp, keep_near), a row of
// kLanes entries at a time: explicit AVX-512, else a loop that GCC
// vectorises for the ISA.
#include <cstdint>

#include "kernels/block_forces.hpp"
#include "kernels/neighbours.hpp"

namespace jamdem::JAMDEM_ISA_NS {
namespace {

// Bit l of near[r]: whether the entry of lane l in built row r of block b
// (list.built_sliced, list.built_lane_particle) is no padding and lies
// within near_skin of touching, from the calling thread's records
// (share_begin: its share's first particle). The reach is widened by a
// part in 1e6 so that no rounding leaves out a pair at the edge: a pair
// kept needlessly adds an exact zero to the force sums.
#if defined(__AVX512F__)
#pragma GCC diagnostic push  // as in block_forces_avx512.hpp: GCC 12 warns inside its own avx512fintrin.h
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
// With the AVX-512 force kernel's record loads and transpose
// (block_forces_avx512.hpp): with GCC's own vectorisation of the loop below
// a filter took about 1.4x as long (bench/README.md, step 22).
void near_masks(const double* records, const NeighbourList& list, std::size_t b, std::size_t share_begin, double L,
                double near_skin, std::uint8_t* near) {
  const std::uint32_t* lane = list.built_lane_particle.data() + b * kLanes;
  __m512d own[8];
  load_own(records, lane, share_begin, own);
  alignas(32) std::uint32_t self[kLanes];
  for (std::uint32_t l = 0; l < kLanes; ++l) self[l] = lane_record(lane, l, share_begin);
  const __m256i selves = _mm256_load_si256(reinterpret_cast<const __m256i*>(self));
  const __m512d half = _mm512_set1_pd(0.5), box = _mm512_set1_pd(L), widen = _mm512_set1_pd(1 + 1e-6);
  const __m512d own_reach = _mm512_add_pd(_mm512_mul_pd(half, own[Record::diameter]), _mm512_set1_pd(near_skin));
  const std::uint32_t* js = list.built_sliced.data();
  for (std::uint32_t e = list.block_offset[b], row = 0; e < list.block_offset[b + 1]; e += kLanes, ++row) {
    __m512d j[8];
    load_fields(records, js + e, j);
    const auto image = [&](int f) {
      const __m512d d = _mm512_sub_pd(own[f], j[f]);
      return _mm512_mul_pd(box, _mm512_sub_pd(d, _mm512_roundscale_pd(d, _MM_FROUND_CUR_DIRECTION)));
    };
    const __m512d x = image(Record::sx), y = image(Record::sy), z = image(Record::sz);
    const __m512d r2 = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(x, x), _mm512_mul_pd(y, y)), _mm512_mul_pd(z, z));
    const __m512d reach = _mm512_mul_pd(_mm512_add_pd(own_reach, _mm512_mul_pd(half, j[Record::diameter])), widen);
    const __mmask8 not_self =
        _mm256_cmpneq_epu32_mask(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(js + e)), selves);
    const __mmask8 kept = _mm512_mask_cmp_pd_mask(not_self, r2, _mm512_mul_pd(reach, reach), _CMP_LT_OQ);
    near[row] = static_cast<std::uint8_t>(kept);
  }
}
#pragma GCC diagnostic pop
#else
void near_masks(const double* records, const NeighbourList& list, std::size_t b, std::size_t share_begin, double L,
                double near_skin, std::uint8_t* near) {
  constexpr std::uint32_t kLanes = NeighbourList::kLanes;
  const std::uint32_t* lane = list.built_lane_particle.data() + b * kLanes;
  alignas(64) double sx[kLanes], sy[kLanes], sz[kLanes], reach[kLanes];
  alignas(32) std::uint32_t self[kLanes];  // record offsets; spare lanes copy lane 0, whose entries they hold
  for (std::uint32_t l = 0; l < kLanes; ++l) {
    self[l] = lane_record(lane, l, share_begin);
    const double* own = records + self[l];
    sx[l] = own[Record::sx], sy[l] = own[Record::sy], sz[l] = own[Record::sz];
    reach[l] = 0.5 * own[Record::diameter] + near_skin;
  }
  const std::uint32_t* __restrict js = list.built_sliced.data();
  const double* __restrict r = records;
  for (std::uint32_t e = list.block_offset[b], row = 0; e < list.block_offset[b + 1]; e += kLanes, ++row) {
    std::uint32_t bits = 0;
#pragma omp simd reduction(| : bits)
    for (std::uint32_t l = 0; l < kLanes; ++l) {
      const std::size_t j = js[e + l];
      const double dx = sx[l] - r[j + Record::sx], dy = sy[l] - r[j + Record::sy], dz = sz[l] - r[j + Record::sz];
      const double x = L * (dx - __builtin_rint(dx)), y = L * (dy - __builtin_rint(dy));
      const double z = L * (dz - __builtin_rint(dz));
      const double reach_ij = (reach[l] + 0.5 * r[j + Record::diameter]) * (1 + 1e-6);
      const bool kept = js[e + l] != self[l] && x * x + y * y + z * z < reach_ij * reach_ij;
      bits |= static_cast<std::uint32_t>(kept) << l;
    }
    near[row] = static_cast<std::uint8_t>(bits);
  }
}
#endif

}  // namespace
}  // namespace jamdem::JAMDEM_ISA_NS
