#pragma once
// Part of kernels/contact_forces.cpp (compiled for x86-64-v4), which
// includes it in the ISA's namespace: the force kernel with explicit AVX-512
// vectors.
#include <immintrin.h>

#include <cstdint>

#include "kernels/block_forces.hpp"
#include "kernels/lane_law.hpp"
#include "kernels/records_simd.hpp"
#include "kernels/sum_pair_forces_256.hpp"

namespace jamdem::JAMDEM_ISA_NS {
namespace {

constexpr std::uint32_t kLanes = NeighbourList::kLanes;

// GCC 12 warns inside its own avx512fintrin.h, whose masked intrinsics start
// from a deliberately undefined register: not a defect of this code.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

// Block b with explicit 512-bit vectors, the 8 lanes in one register: GCC
// vectorises the portable loop (block_forces_portable.hpp) less well, and
// leaves each row a long dependency chain that the core overlaps little with
// the next row. Here R rows go at once, statement by statement, so their
// chains interleave (kernels/lane_law.hpp, which also keeps the forces the
// portable kernel's bits: tests/test_forces.cpp).

// The 8 records at offset[0..7] (sliced entries: NeighbourList), transposed into fields.
inline void load_fields(const double* records, const std::uint32_t* offset, __m512d field[8]) {
  for (std::uint32_t l = 0; l < kLanes; ++l)
    field[l] = _mm512_load_pd(records + offset[l]);
  transpose8(field);
}

// The lane operations of kernels/lane_law.hpp, 8 lanes to a register.
struct Avx512 {
  using Reg = __m512d;
  using Mask = __mmask8;
  static Reg add(Reg a, Reg b) { return _mm512_add_pd(a, b); }
  static Reg sub(Reg a, Reg b) { return _mm512_sub_pd(a, b); }
  static Reg mul(Reg a, Reg b) { return _mm512_mul_pd(a, b); }
  static Reg rint(Reg a) { return _mm512_roundscale_pd(a, _MM_FROUND_CUR_DIRECTION); }
  static Mask touching(Reg r2, Reg sigma2) {
    return _mm512_cmp_pd_mask(r2, sigma2, _CMP_LT_OQ) & _mm512_cmp_pd_mask(r2, _mm512_setzero_pd(), _CMP_GT_OQ);
  }
  static Reg mul_if(Mask m, Reg a, Reg b) { return _mm512_maskz_mul_pd(m, a, b); }
  static Reg seed(Reg r2) {
    return _mm512_castsi512_pd(
        _mm512_sub_epi64(_mm512_set1_epi64(0x5fe6eb50c7b537a9), _mm512_srli_epi64(_mm512_castpd_si512(r2), 1)));
  }
};

// Rows [e, e + R kLanes) of the sliced lists, a block's, own[0..7] its
// particles' fields, into the sums f[0..2]. Prefetches rows ahead up to prefetch_until.
template <int R>
inline void add_rows(const __m512d own[8], const LaneConstants<Avx512>& c, const double* records,
                     const std::uint32_t* sliced, std::uint32_t e, std::uint32_t prefetch_until, __m512d f[3]) {
  prefetch_rows(records, sliced, e, R, prefetch_until);
  const std::uint32_t* js = sliced + e;
  __m512d j[R][8];
  for (int u = 0; u < R; ++u) load_fields(records, js + u * kLanes, j[u]);
  add_lane_law<Avx512, R>([&](int) { return own; }, j, c, [&](int) { return f; });
}

inline LaneConstants<Avx512> lane_constants(const ForceConstants& constants) {
  return {_mm512_set1_pd(0.5),         _mm512_set1_pd(1.5),       _mm512_set1_pd(constants.L),
          _mm512_set1_pd(constants.v_scale), _mm512_set1_pd(constants.k), _mm512_set1_pd(constants.gamma)};
}

// The fields of the particles of a block's lanes (lane: its kLanes
// particles), spare lanes copying lane 0.
inline void load_own(const double* records, const std::uint32_t* lane, std::size_t share_begin, __m512d fields[8]) {
  std::uint32_t own[kLanes];  // record offsets
  for (std::uint32_t l = 0; l < kLanes; ++l) own[l] = lane_record(lane, l, share_begin);
  load_fields(records, own, fields);
}

// Pair forces: rows [e, e + R kLanes) of the half lists into their slots
// (entry - first_slot) of pair_force, (x, y, z, 0) each.
template <int R>
inline void store_pair_rows(const __m512d own[8], const LaneConstants<Avx512>& c, const double* records,
                            const std::uint32_t* half_sliced, std::uint32_t e, std::uint32_t prefetch_until,
                            double* pair_force, std::uint32_t first_slot) {
  prefetch_rows(records, half_sliced, e, R, prefetch_until);
  const std::uint32_t* js = half_sliced + e;
  __m512d j[R][8];
  for (int u = 0; u < R; ++u) load_fields(records, js + u * kLanes, j[u]);
  lane_law<Avx512, R>([&](int) { return own; }, j, c, [&](int u, __m512d fx, __m512d fy, __m512d fz) {
    double* out = pair_force + 4 * std::size_t{e - first_slot + u * kLanes};  // entries e + 8 u ...
    const __m512d zero = _mm512_setzero_pd();
    const __m512d xy_even = _mm512_unpacklo_pd(fx, fy), xy_odd = _mm512_unpackhi_pd(fx, fy);  // x0 y0 x2 y2 ...
    const __m512d z_even = _mm512_unpacklo_pd(fz, zero), z_odd = _mm512_unpackhi_pd(fz, zero);  // z0 0 z2 0 ...
    const __m512i lo = _mm512_set_epi64(11, 10, 3, 2, 9, 8, 1, 0), hi = _mm512_set_epi64(15, 14, 7, 6, 13, 12, 5, 4);
    const __m512d s02 = _mm512_permutex2var_pd(xy_even, lo, z_even), s46 = _mm512_permutex2var_pd(xy_even, hi, z_even);
    const __m512d s13 = _mm512_permutex2var_pd(xy_odd, lo, z_odd), s57 = _mm512_permutex2var_pd(xy_odd, hi, z_odd);
    _mm256_store_pd(out, _mm512_castpd512_pd256(s02));
    _mm256_store_pd(out + 4, _mm512_castpd512_pd256(s13));
    _mm256_store_pd(out + 8, _mm512_extractf64x4_pd(s02, 1));
    _mm256_store_pd(out + 12, _mm512_extractf64x4_pd(s13, 1));
    _mm256_store_pd(out + 16, _mm512_castpd512_pd256(s46));
    _mm256_store_pd(out + 20, _mm512_castpd512_pd256(s57));
    _mm256_store_pd(out + 24, _mm512_extractf64x4_pd(s46, 1));
    _mm256_store_pd(out + 28, _mm512_extractf64x4_pd(s57, 1));
  });
}

void pair_block_forces(const double* records, const NeighbourList& list, std::size_t b, std::size_t share_begin,
                       const ForceConstants& constants, std::uint32_t prefetch_until, double* pair_force,
                       std::uint32_t first_slot) {
  __m512d fields[8];
  load_own(records, list.half_lane_particle.data() + b * kLanes, share_begin, fields);
  const LaneConstants<Avx512> c = lane_constants(constants);
  const std::uint32_t* js = list.half_sliced.data();
  std::uint32_t e = list.half_row_begin[b];
  const std::uint32_t end = list.half_row_end[b];
  for (; e + 4 * kLanes <= end; e += 4 * kLanes)
    store_pair_rows<4>(fields, c, records, js, e, prefetch_until, pair_force, first_slot);
  for (; e + 2 * kLanes <= end; e += 2 * kLanes)
    store_pair_rows<2>(fields, c, records, js, e, prefetch_until, pair_force, first_slot);
  if (e < end) store_pair_rows<1>(fields, c, records, js, e, prefetch_until, pair_force, first_slot);
}

void block_forces(const double* records, const NeighbourList& list, std::size_t b, std::size_t share_begin,
                  const ForceConstants& constants, std::uint32_t prefetch_until, Particles& p) {
  const std::uint32_t* lane = list.lane_particle.data() + b * kLanes;
  __m512d fields[8];
  load_own(records, lane, share_begin, fields);
  const LaneConstants<Avx512> c = lane_constants(constants);
  __m512d f[3] = {_mm512_setzero_pd(), _mm512_setzero_pd(), _mm512_setzero_pd()};
  const std::uint32_t* js = list.sliced.data();
  std::uint32_t e = list.block_offset[b];
  const std::uint32_t end = list.row_end[b];
  for (; e + 4 * kLanes <= end; e += 4 * kLanes) add_rows<4>(fields, c, records, js, e, prefetch_until, f);
  for (; e + 2 * kLanes <= end; e += 2 * kLanes) add_rows<2>(fields, c, records, js, e, prefetch_until, f);
  if (e < end) add_rows<1>(fields, c, records, js, e, prefetch_until, f);
  // Plain stores, not scatters: AMD's scatters are microcoded, and three of
  // them cost Zen 5 about 5% of the kernel (bench/README.md, step 21).
  alignas(64) double sum[3][kLanes];
  for (int c = 0; c < 3; ++c) _mm512_store_pd(sum[c], f[c]);
  for (std::uint32_t l = 0; l < kLanes && lane[l] != NeighbourList::kNoParticle; ++l) {
    p.fx[lane[l]] = sum[0][l];
    p.fy[lane[l]] = sum[1][l];
    p.fz[lane[l]] = sum[2][l];
  }
}
// Measurements: the parts of rows [e, e + R kLanes) of the built rows, a
// block's whose rows begin at `begin`, into parts at entry - begin.
template <int R>
inline void store_parts_rows(const __m512d own[8], const LaneConstants<Avx512>& c, const double* records,
                             const std::uint32_t* built_sliced, std::uint32_t e, std::uint32_t begin,
                             BlockParts& parts) {
  __m512d j[R][8];
  for (int u = 0; u < R; ++u) load_fields(records, built_sliced + e + u * kLanes, j[u]);
  using Reg = Avx512::Reg;
  lane_parts<Avx512, R>([&](int) { return own; }, j, c,
                        [&](int u, Reg x, Reg y, Reg z, Reg overlap, Reg f_over_r, __mmask8 touching) {
                          const std::size_t at = e - begin + u * kLanes;
                          _mm512_store_pd(parts.x.data() + at, x);
                          _mm512_store_pd(parts.y.data() + at, y);
                          _mm512_store_pd(parts.z.data() + at, z);
                          _mm512_store_pd(parts.overlap.data() + at, overlap);
                          _mm512_store_pd(parts.f_over_r.data() + at, f_over_r);
                          for (std::uint32_t l = 0; l < kLanes; ++l) parts.touching[at + l] = (touching >> l) & 1u;
                        });
}

void block_parts(const double* records, const NeighbourList& list, std::size_t b, std::size_t share_begin,
                 const ForceConstants& constants, BlockParts& parts) {
  __m512d fields[8];
  load_own(records, list.built_lane_particle.data() + b * kLanes, share_begin, fields);
  const LaneConstants<Avx512> c = lane_constants(constants);
  const std::uint32_t begin = list.block_offset[b], end = list.block_offset[b + 1];
  std::uint32_t e = begin;
  for (; e + 2 * kLanes <= end; e += 2 * kLanes)
    store_parts_rows<2>(fields, c, records, list.built_sliced.data(), e, begin, parts);
  if (e < end) store_parts_rows<1>(fields, c, records, list.built_sliced.data(), e, begin, parts);
}
#pragma GCC diagnostic pop

}  // namespace
}  // namespace jamdem::JAMDEM_ISA_NS
