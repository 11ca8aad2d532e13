#pragma once
// Part of kernels/contact_forces.cpp (compiled for x86-64-v3), which includes
// it in the ISA's namespace: the force kernel with explicit AVX2 vectors, the
// 8 lanes of a block in two 256-bit halves. The auto-vectorised portable loop
// ran 3.2x slower than the AVX-512 kernel here: AVX2 has no gather GCC
// will use, so it loaded each lane's seven fields one double at a time
// (bench/README.md, "The AVX2 path"). Here the records are loaded 16 bytes
// at a time and transposed, as the AVX-512 kernel does with whole records,
// and R rows go at once for the reason given in block_forces_avx512.hpp.
// The operations are pair_contact's, in its order: the same bits.
#include <immintrin.h>

#include <cstdint>

#include "kernels/block_forces.hpp"
#include "kernels/pair_contact.hpp"

namespace jamdem::JAMDEM_ISA_NS {
namespace {

using P = PackedParticles;
constexpr std::uint32_t W = NeighbourList::kLanes;

// Fields of the records index[0..3] (8 doubles each), one lane per record:
// field[f] lane l = field f of record l. Fields 2k and 2k+1 come from one
// 16-byte load per record: records 0 and 2 in one register, 1 and 3 in
// another, then unpacked.
inline void load_fields(const double* records, const std::uint32_t* index, __m256d field[8]) {
  const double* r[4];
  for (int l = 0; l < 4; ++l) r[l] = records + std::size_t{P::kFields} * index[l];
  for (int f = 0; f < 8; f += 2) {
    const __m256d a = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_load_pd(r[0] + f)), _mm_load_pd(r[2] + f), 1);
    const __m256d b = _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_load_pd(r[1] + f)), _mm_load_pd(r[3] + f), 1);
    field[f] = _mm256_unpacklo_pd(a, b);
    field[f + 1] = _mm256_unpackhi_pd(a, b);
  }
}

struct Lanes {  // a block's own particles, two halves of four lanes, and the law's constants
  __m256d field[2][8];
  __m256d half, three_halves, L, v_scale, k, gamma;
};

// rint in the current rounding mode (as __builtin_rint in minimum_image), then L times the rest
inline __m256d image(__m256d a, __m256d L) {
  return _mm256_mul_pd(L, _mm256_sub_pd(a, _mm256_round_pd(a, _MM_FROUND_CUR_DIRECTION)));
}

// Rows [e, e + R W) of a block into the sums f[half][0..2]: H = 2 R half rows.
template <int R>
inline void add_rows(const Lanes& i, const double* records, const std::uint32_t* js, __m256d f[2][3]) {
  constexpr int H = 2 * R;
  const __m256d zero = _mm256_setzero_pd();
  __m256d j[H][8], x[H], y[H], z[H], sigma[H], r2[H], half_r2[H], inv_r[H], touching[H], f_over_r[H];
  for (int u = 0; u < H; ++u) load_fields(records, js + u * (W / 2), j[u]);  // half row u: lanes of half u % 2
  for (int u = 0; u < H; ++u) {
    const __m256d* own = i.field[u % 2];
    x[u] = image(_mm256_sub_pd(own[P::kSx], j[u][P::kSx]), i.L);
    y[u] = image(_mm256_sub_pd(own[P::kSy], j[u][P::kSy]), i.L);
    z[u] = image(_mm256_sub_pd(own[P::kSz], j[u][P::kSz]), i.L);
  }
  for (int u = 0; u < H; ++u) {
    const __m256d* own = i.field[u % 2];
    sigma[u] = _mm256_add_pd(_mm256_mul_pd(i.half, own[P::kDiameter]), _mm256_mul_pd(i.half, j[u][P::kDiameter]));
    r2[u] = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(x[u], x[u]), _mm256_mul_pd(y[u], y[u])), _mm256_mul_pd(z[u], z[u]));
    touching[u] = _mm256_and_pd(_mm256_cmp_pd(r2[u], _mm256_mul_pd(sigma[u], sigma[u]), _CMP_LT_OQ),
                                _mm256_cmp_pd(r2[u], zero, _CMP_GT_OQ));
  }
  for (int u = 0; u < H; ++u) {  // inverse_sqrt(r2)
    inv_r[u] = _mm256_castsi256_pd(_mm256_sub_epi64(_mm256_set1_epi64x(0x5fe6eb50c7b537a9),
                                                    _mm256_srli_epi64(_mm256_castpd_si256(r2[u]), 1)));
    half_r2[u] = _mm256_mul_pd(i.half, r2[u]);
  }
  for (int step = 0; step < 4; ++step)
    for (int u = 0; u < H; ++u)
      inv_r[u] = _mm256_mul_pd(
          inv_r[u], _mm256_sub_pd(i.three_halves, _mm256_mul_pd(_mm256_mul_pd(half_r2[u], inv_r[u]), inv_r[u])));
  for (int u = 0; u < H; ++u) {
    const __m256d* own = i.field[u % 2];
    const __m256d overlap = _mm256_sub_pd(sigma[u], _mm256_mul_pd(r2[u], inv_r[u]));
    const __m256d du = _mm256_sub_pd(own[P::kDsx], j[u][P::kDsx]);
    const __m256d dv = _mm256_sub_pd(own[P::kDsy], j[u][P::kDsy]);
    const __m256d dw = _mm256_sub_pd(own[P::kDsz], j[u][P::kDsz]);
    const __m256d vn_r = _mm256_mul_pd(
        i.v_scale, _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(du, x[u]), _mm256_mul_pd(dv, y[u])), _mm256_mul_pd(dw, z[u])));
    const __m256d damping = _mm256_mul_pd(_mm256_mul_pd(i.gamma, vn_r), inv_r[u]);
    // zero where not touching: +0.0, as the scalar law's select gives
    f_over_r[u] = _mm256_and_pd(touching[u], _mm256_mul_pd(_mm256_sub_pd(_mm256_mul_pd(i.k, overlap), damping), inv_r[u]));
  }
  for (int u = 0; u < H; ++u) {  // in row order, each half its own sums
    __m256d* sum = f[u % 2];
    sum[0] = _mm256_add_pd(sum[0], _mm256_mul_pd(f_over_r[u], x[u]));
    sum[1] = _mm256_add_pd(sum[1], _mm256_mul_pd(f_over_r[u], y[u]));
    sum[2] = _mm256_add_pd(sum[2], _mm256_mul_pd(f_over_r[u], z[u]));
  }
}

void block_forces(const double* records, const NeighbourList& list, std::size_t b, std::size_t first,
                  const ForceConstants& law, Particles& p) {
  const std::uint32_t* lane = list.lane_particle.data() + b * W;
  std::uint32_t own[W];  // record indices; spare lanes copy lane 0
  for (std::uint32_t l = 0; l < W; ++l)
    own[l] = static_cast<std::uint32_t>((lane[l] != NeighbourList::kNoParticle ? lane[l] : lane[0]) - first);
  Lanes i;
  load_fields(records, own, i.field[0]);
  load_fields(records, own + W / 2, i.field[1]);
  i.half = _mm256_set1_pd(0.5), i.three_halves = _mm256_set1_pd(1.5);
  i.L = _mm256_set1_pd(law.L), i.v_scale = _mm256_set1_pd(law.v_scale);
  i.k = _mm256_set1_pd(law.k), i.gamma = _mm256_set1_pd(law.gamma);
  __m256d f[2][3];
  for (auto& half : f)
    for (auto& sum : half) sum = _mm256_setzero_pd();
  const std::uint32_t* js = list.sliced.data();
  std::uint32_t e = list.block_offset[b];
  const std::uint32_t end = list.block_offset[b + 1];
  for (; e + 2 * W <= end; e += 2 * W) add_rows<2>(i, records, js + e, f);
  if (e < end) add_rows<1>(i, records, js + e, f);
  alignas(32) double sum[3][W];
  for (int c = 0; c < 3; ++c) {
    _mm256_store_pd(sum[c], f[0][c]);
    _mm256_store_pd(sum[c] + W / 2, f[1][c]);
  }
  for (std::uint32_t l = 0; l < W && lane[l] != NeighbourList::kNoParticle; ++l) {
    p.fx[lane[l]] = sum[0][l];
    p.fy[lane[l]] = sum[1][l];
    p.fz[lane[l]] = sum[2][l];
  }
}

}  // namespace
}  // namespace jamdem::JAMDEM_ISA_NS
