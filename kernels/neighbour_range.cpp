// Compiled once per ISA path (CMakeLists.txt, jamdem_isa_kernels): the
// distance test of a neighbour build (kernels/neighbours.cpp), its one loop
// that vectorises, over a cell's candidates in contiguous arrays
// (kernels/candidates.hpp). In the baseline engine it ran scalar, without SSE4.1's
// rounding for the minimum image: a sixth of the step at N = 3375 on AVX2
// (bench/README.md, "Per host"). -ffp-contract=off keeps every path's
// decisions alike; the forces would not change with them anyway (a pair in
// the skin adds an exact zero).
#include <algorithm>
#include <array>
#include <type_traits>

#if defined(__AVX2__)
#include <immintrin.h>
#endif

#include "kernels/isa_kernels.hpp"

namespace jamdem::JAMDEM_ISA_NS {

namespace {

constexpr std::size_t kRankSortMax = 64;  // longer lists: sort_by_id

// The candidates' keys within range of particle i, in the candidates'
// order; `found` has room for kLanes more than the candidates.
#if defined(__AVX512F__)
#pragma GCC diagnostic push  // as in block_forces_avx512.hpp: GCC 12 warns inside its own avx512fintrin.h
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
// Explicit AVX-512: the compaction compresses each 8 keys in a register
// (vpcompressq) and stores all 8, where GCC's loop below compacts one
// candidate at a time. The arithmetic is the loop's, operation for
// operation (no FMA: -ffp-contract=off), so every path keeps the same pairs.
std::size_t keep_within_range(const Particles& p, std::size_t i, const Candidates& candidates, double L, double skin,
                              std::uint64_t* found) {
  const __m512d xi = _mm512_set1_pd(p.sx[i]), yi = _mm512_set1_pd(p.sy[i]), zi = _mm512_set1_pd(p.sz[i]);
  const __m512d di = _mm512_set1_pd(p.diameter[i]), half = _mm512_set1_pd(0.5), reach = _mm512_set1_pd(skin);
  const __m512d LL = _mm512_set1_pd(L * L);
  const __m512i self = _mm512_set1_epi64(static_cast<long long>(i)), index = _mm512_set1_epi64(0xffffffff);
  const auto image = [](__m512d a) {  // minimum_image: a - rint(a)
    return _mm512_sub_pd(a, _mm512_roundscale_pd(a, _MM_FROUND_CUR_DIRECTION));
  };
  std::size_t kept = 0;
  for (std::size_t k = 0; k < candidates.count; k += 8) {
    const __mmask8 valid = candidates.count - k >= 8 ? 0xff : static_cast<__mmask8>((1u << (candidates.count - k)) - 1);
    const __m512d dx = image(_mm512_sub_pd(xi, _mm512_maskz_loadu_pd(valid, candidates.sx.data() + k)));
    const __m512d dy = image(_mm512_sub_pd(yi, _mm512_maskz_loadu_pd(valid, candidates.sy.data() + k)));
    const __m512d dz = image(_mm512_sub_pd(zi, _mm512_maskz_loadu_pd(valid, candidates.sz.data() + k)));
    const __m512d r2 = _mm512_mul_pd(
        LL, _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy)), _mm512_mul_pd(dz, dz)));
    const __m512d range = _mm512_add_pd(
        _mm512_mul_pd(half, _mm512_add_pd(di, _mm512_maskz_loadu_pd(valid, candidates.diameter.data() + k))), reach);
    const __m512i keys = _mm512_maskz_loadu_epi64(valid, candidates.key.data() + k);
    const __mmask8 near = _mm512_mask_cmp_pd_mask(valid, r2, _mm512_mul_pd(range, range), _CMP_LT_OQ) &
                          _mm512_cmpneq_epi64_mask(_mm512_and_si512(keys, index), self);
    _mm512_storeu_si512(found + kept, _mm512_maskz_compress_epi64(near, keys));
    kept += static_cast<std::size_t>(__builtin_popcount(near));
  }
  return kept;
}
#pragma GCC diagnostic pop
#elif defined(__AVX2__)
// Explicit AVX2, as the AVX-512 code above, 4 candidates at a time: AVX2
// has no compress, so a table of the 16 masks' permutations packs the keys
// kept to the front of the register.
std::size_t keep_within_range(const Particles& p, std::size_t i, const Candidates& candidates, double L, double skin,
                              std::uint64_t* found) {
  static constexpr auto kPack = [] {  // kPack[m]: the 32-bit halves of the keys of mask m, packed to the front
    std::array<std::array<std::int32_t, 8>, 16> pack{};
    for (int m = 0; m < 16; ++m) {
      int at = 0;
      for (int l = 0; l < 4; ++l)
        if (m >> l & 1) pack[m][at++] = 2 * l, pack[m][at++] = 2 * l + 1;
    }
    return pack;
  }();
  const __m256d xi = _mm256_set1_pd(p.sx[i]), yi = _mm256_set1_pd(p.sy[i]), zi = _mm256_set1_pd(p.sz[i]);
  const __m256d di = _mm256_set1_pd(p.diameter[i]), half = _mm256_set1_pd(0.5), reach = _mm256_set1_pd(skin);
  const __m256d LL = _mm256_set1_pd(L * L);
  const __m256i self = _mm256_set1_epi64x(static_cast<long long>(i)), index = _mm256_set1_epi64x(0xffffffff);
  const auto image = [](__m256d a) {  // minimum_image: a - rint(a)
    return _mm256_sub_pd(a, _mm256_round_pd(a, _MM_FROUND_CUR_DIRECTION));
  };
  std::size_t kept = 0;
  // 4 candidates from k; the last few masked (a masked load reads nothing
  // past the end; masking every chunk made builds at N = 3375 6% slower).
  const auto test = [&](std::size_t k, auto masked) {
    const __m256i valid = masked ? _mm256_cmpgt_epi64(_mm256_set1_epi64x(static_cast<long long>(candidates.count - k)),
                                                      _mm256_setr_epi64x(0, 1, 2, 3))
                                 : _mm256_set1_epi64x(-1);
    const auto load = [&](const AlignedVector<double>& a) {
      return masked ? _mm256_maskload_pd(a.data() + k, valid) : _mm256_load_pd(a.data() + k);
    };
    const long long* key = reinterpret_cast<const long long*>(candidates.key.data() + k);
    const __m256d dx = image(_mm256_sub_pd(xi, load(candidates.sx)));
    const __m256d dy = image(_mm256_sub_pd(yi, load(candidates.sy)));
    const __m256d dz = image(_mm256_sub_pd(zi, load(candidates.sz)));
    const __m256d r2 = _mm256_mul_pd(
        LL, _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)), _mm256_mul_pd(dz, dz)));
    const __m256d range = _mm256_add_pd(_mm256_mul_pd(half, _mm256_add_pd(di, load(candidates.diameter))), reach);
    const __m256i keys = masked ? _mm256_maskload_epi64(key, valid)
                                : _mm256_load_si256(reinterpret_cast<const __m256i*>(key));
    const __m256i other = _mm256_andnot_si256(_mm256_cmpeq_epi64(_mm256_and_si256(keys, index), self), valid);
    const int near = _mm256_movemask_pd(
        _mm256_and_pd(_mm256_cmp_pd(r2, _mm256_mul_pd(range, range), _CMP_LT_OQ), _mm256_castsi256_pd(other)));
    const __m256i order = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(kPack[near].data()));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(found + kept), _mm256_permutevar8x32_epi32(keys, order));
    kept += static_cast<std::size_t>(__builtin_popcount(static_cast<unsigned>(near)));
  };
  const std::size_t whole = candidates.count / 4 * 4;
  for (std::size_t k = 0; k < whole; k += 4) test(k, std::false_type{});
  if (whole < candidates.count) test(whole, std::true_type{});
  return kept;
}
#else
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

#endif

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
