#pragma once
// Part of kernels/contact_forces.cpp (compiled for x86-64-v3), which includes
// it in the ISA's namespace: the force kernel with explicit AVX2 vectors, the
// 8 lanes of a block in two 256-bit halves. The auto-vectorised portable loop
// was several times slower than the AVX-512 kernel: AVX2 has no gather GCC
// will use, so it loaded each lane's seven fields one double at a time
// (bench/README.md, "ISA paths"). Here the records are loaded 16 bytes
// at a time and transposed, as the AVX-512 kernel does with whole records,
// and two rows go at once; the arithmetic is kernels/lane_law.hpp's, as in
// the AVX-512 kernel: the same bits.
#include <immintrin.h>

#include <cstdint>

#include "kernels/block_forces.hpp"
#include "kernels/lane_law.hpp"
#include "kernels/sum_pair_forces_256.hpp"

namespace jamdem::JAMDEM_ISA_NS {
namespace {

constexpr std::uint32_t kLanes = NeighbourList::kLanes;

// Fields of the records at offset[0..3] (sliced entries: NeighbourList), one lane per record:
// field[f] lane l = field f of record l. Fields 2k and 2k+1 come from one
// 16-byte load per record: records 0 and 2 in one register, 1 and 3 in
// another, then unpacked.
inline void load_fields(const double* records, const std::uint32_t* offset, __m256d field[8]) {
  const double* r[4];
  for (int l = 0; l < 4; ++l) r[l] = records + offset[l];
  for (int f = 0; f < 8; f += 2) {
    const __m256d a = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_load_pd(r[0] + f)), _mm_load_pd(r[2] + f), 1);
    const __m256d b = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_load_pd(r[1] + f)), _mm_load_pd(r[3] + f), 1);
    field[f] = _mm256_unpacklo_pd(a, b);
    field[f + 1] = _mm256_unpackhi_pd(a, b);
  }
}

// The lane operations of kernels/lane_law.hpp, 4 lanes to a register.
struct Avx2 {
  using Reg = __m256d;
  using Mask = __m256d;  // all ones or all zeros in each lane
  static Reg add(Reg a, Reg b) { return _mm256_add_pd(a, b); }
  static Reg sub(Reg a, Reg b) { return _mm256_sub_pd(a, b); }
  static Reg mul(Reg a, Reg b) { return _mm256_mul_pd(a, b); }
  static Reg rint(Reg a) { return _mm256_round_pd(a, _MM_FROUND_CUR_DIRECTION); }
  static Mask touching(Reg r2, Reg sigma2) {
    return _mm256_and_pd(_mm256_cmp_pd(r2, sigma2, _CMP_LT_OQ), _mm256_cmp_pd(r2, _mm256_setzero_pd(), _CMP_GT_OQ));
  }
  static Reg mul_if(Mask m, Reg a, Reg b) { return _mm256_and_pd(m, _mm256_mul_pd(a, b)); }  // +0.0 where not
  static Reg seed(Reg r2) {
    return _mm256_castsi256_pd(
        _mm256_sub_epi64(_mm256_set1_epi64x(0x5fe6eb50c7b537a9), _mm256_srli_epi64(_mm256_castpd_si256(r2), 1)));
  }
};

// Rows [e, e + R kLanes) of the sliced lists, a block's, own[half][0..7] its
// particles' fields, into the sums f[half][0..2]: 2 R half rows, half row u
// the lanes of half u % 2. Prefetches rows ahead up to prefetch_until.
template <int R>
inline void add_rows(const __m256d own[2][8], const LaneConstants<Avx2>& c, const double* records,
                     const std::uint32_t* sliced, std::uint32_t e, std::uint32_t prefetch_until, __m256d f[2][3]) {
  prefetch_rows(records, sliced, e, R, prefetch_until);
  constexpr int H = 2 * R;
  const std::uint32_t* js = sliced + e;
  __m256d j[H][8];
  for (int u = 0; u < H; ++u) load_fields(records, js + u * (kLanes / 2), j[u]);
  add_lane_law<Avx2, H>([&](int u) { return own[u % 2]; }, j, c, [&](int u) { return f[u % 2]; });
}

// The fields of the particles of a block's lanes (lane: its kLanes
// particles), spare lanes copying lane 0, into fields[half][0..7].
inline void load_own(const double* records, const std::uint32_t* lane, std::size_t share_begin,
                     __m256d fields[2][8]) {
  std::uint32_t own[kLanes];  // record offsets
  for (std::uint32_t l = 0; l < kLanes; ++l) own[l] = lane_record(lane, l, share_begin);
  load_fields(records, own, fields[0]);
  load_fields(records, own + kLanes / 2, fields[1]);
}

inline LaneConstants<Avx2> lane_constants(const ForceConstants& constants) {
  return {_mm256_set1_pd(0.5),         _mm256_set1_pd(1.5),       _mm256_set1_pd(constants.L),
          _mm256_set1_pd(constants.v_scale), _mm256_set1_pd(constants.k), _mm256_set1_pd(constants.gamma)};
}

// Pair forces: rows [e, e + R kLanes) of the half lists into their slots
// (entry - first_slot) of pair_force, (x, y, z, 0) each.
template <int R>
inline void store_pair_rows(const __m256d own[2][8], const LaneConstants<Avx2>& c, const double* records,
                            const std::uint32_t* half_sliced, std::uint32_t e, std::uint32_t prefetch_until,
                            double* pair_force, std::uint32_t first_slot) {
  prefetch_rows(records, half_sliced, e, R, prefetch_until);
  constexpr int H = 2 * R;
  const std::uint32_t* js = half_sliced + e;
  __m256d j[H][8];
  for (int u = 0; u < H; ++u) load_fields(records, js + u * (kLanes / 2), j[u]);
  lane_law<Avx2, H>([&](int u) { return own[u % 2]; }, j, c, [&](int u, __m256d fx, __m256d fy, __m256d fz) {
    double* out = pair_force + 4 * std::size_t{e - first_slot + u * (kLanes / 2)};  // entries e + 4 u ...
    const __m256d zero = _mm256_setzero_pd();
    const __m256d xy02 = _mm256_unpacklo_pd(fx, fy), xy13 = _mm256_unpackhi_pd(fx, fy);
    const __m256d z02 = _mm256_unpacklo_pd(fz, zero), z13 = _mm256_unpackhi_pd(fz, zero);
    _mm256_store_pd(out, _mm256_permute2f128_pd(xy02, z02, 0x20));
    _mm256_store_pd(out + 4, _mm256_permute2f128_pd(xy13, z13, 0x20));
    _mm256_store_pd(out + 8, _mm256_permute2f128_pd(xy02, z02, 0x31));
    _mm256_store_pd(out + 12, _mm256_permute2f128_pd(xy13, z13, 0x31));
  });
}

void pair_block_forces(const double* records, const NeighbourList& list, std::size_t b, std::size_t share_begin,
                       const ForceConstants& constants, std::uint32_t prefetch_until, double* pair_force,
                       std::uint32_t first_slot) {
  __m256d fields[2][8];
  load_own(records, list.half_lane_particle.data() + b * kLanes, share_begin, fields);
  const LaneConstants<Avx2> c = lane_constants(constants);
  const std::uint32_t* js = list.half_sliced.data();
  std::uint32_t e = list.half_row_begin[b];
  const std::uint32_t end = list.half_row_end[b];
  for (; e + 2 * kLanes <= end; e += 2 * kLanes)
    store_pair_rows<2>(fields, c, records, js, e, prefetch_until, pair_force, first_slot);
  if (e < end) store_pair_rows<1>(fields, c, records, js, e, prefetch_until, pair_force, first_slot);
}

void block_forces(const double* records, const NeighbourList& list, std::size_t b, std::size_t share_begin,
                  const ForceConstants& constants, std::uint32_t prefetch_until, Particles& p) {
  const std::uint32_t* lane = list.lane_particle.data() + b * kLanes;
  __m256d fields[2][8];
  load_own(records, lane, share_begin, fields);
  const LaneConstants<Avx2> c = lane_constants(constants);
  __m256d f[2][3];
  for (auto& half : f)
    for (auto& sum : half) sum = _mm256_setzero_pd();
  const std::uint32_t* js = list.sliced.data();
  std::uint32_t e = list.block_offset[b];
  const std::uint32_t end = list.row_end[b];
  for (; e + 2 * kLanes <= end; e += 2 * kLanes) add_rows<2>(fields, c, records, js, e, prefetch_until, f);
  if (e < end) add_rows<1>(fields, c, records, js, e, prefetch_until, f);
  alignas(32) double sum[3][kLanes];
  for (int c = 0; c < 3; ++c) {
    _mm256_store_pd(sum[c], f[0][c]);
    _mm256_store_pd(sum[c] + kLanes / 2, f[1][c]);
  }
  for (std::uint32_t l = 0; l < kLanes && lane[l] != NeighbourList::kNoParticle; ++l) {
    p.fx[lane[l]] = sum[0][l];
    p.fy[lane[l]] = sum[1][l];
    p.fz[lane[l]] = sum[2][l];
  }
}

// Measurements: the parts of rows [e, e + R kLanes) of the built rows, a
// block's whose rows begin at `begin`, into parts at entry - begin: 2 R half
// rows, half row u the lanes of half u % 2.
template <int R>
inline void store_parts_rows(const __m256d own[2][8], const LaneConstants<Avx2>& c, const double* records,
                             const std::uint32_t* built_sliced, std::uint32_t e, std::uint32_t begin,
                             BlockParts& parts) {
  constexpr int H = 2 * R;
  __m256d j[H][8];
  for (int u = 0; u < H; ++u) load_fields(records, built_sliced + e + u * (kLanes / 2), j[u]);
  lane_parts<Avx2, H>([&](int u) { return own[u % 2]; }, j, c,
                      [&](int u, __m256d x, __m256d y, __m256d z, __m256d overlap, __m256d f_over_r, __m256d touching) {
                        const std::size_t at = e - begin + u * (kLanes / 2);
                        _mm256_store_pd(parts.x.data() + at, x);
                        _mm256_store_pd(parts.y.data() + at, y);
                        _mm256_store_pd(parts.z.data() + at, z);
                        _mm256_store_pd(parts.overlap.data() + at, overlap);
                        _mm256_store_pd(parts.f_over_r.data() + at, f_over_r);
                        const int bits = _mm256_movemask_pd(touching);
                        for (std::uint32_t l = 0; l < kLanes / 2; ++l) parts.touching[at + l] = (bits >> l) & 1;
                      });
}

void block_parts(const double* records, const NeighbourList& list, std::size_t b, std::size_t share_begin,
                 const ForceConstants& constants, BlockParts& parts) {
  __m256d fields[2][8];
  load_own(records, list.built_lane_particle.data() + b * kLanes, share_begin, fields);
  const LaneConstants<Avx2> c = lane_constants(constants);
  const std::uint32_t begin = list.block_offset[b], end = list.block_offset[b + 1];
  std::uint32_t e = begin;
  for (; e + 2 * kLanes <= end; e += 2 * kLanes)
    store_parts_rows<2>(fields, c, records, list.built_sliced.data(), e, begin, parts);
  if (e < end) store_parts_rows<1>(fields, c, records, list.built_sliced.data(), e, begin, parts);
}

}  // namespace
}  // namespace jamdem::JAMDEM_ISA_NS
