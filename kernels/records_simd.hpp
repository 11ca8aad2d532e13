#pragma once
// Records (kernels/packed_particles.hpp) to and from fields, 8 or 4 particles
// at a time, for the ISA paths' kernels (compiled once per path, each in the
// ISA's namespace): the force kernel transposes its neighbours' records
// into fields, the integration its particles' fields into their records.
// Moves only: no value changes.
#include <cstdint>

#if defined(__AVX2__) || defined(__AVX512F__)
#include <immintrin.h>
#endif

#include "kernels/packed_particles.hpp"

namespace jamdem::JAMDEM_ISA_NS {
namespace {

// GCC 12 warns inside its own avx512fintrin.h, whose masked intrinsics start
// from a deliberately undefined register: not a defect of this code.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wuninitialized"
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

#if defined(__AVX512F__)
// r[0..7] (8 doubles each) in, transposed out: r[f] lane l = r[l] slot f
// before. Records to fields, or fields to records.
inline void transpose8(__m512d r[8]) {
  __m512d t[8], u[8];
  for (int i = 0; i < 4; ++i) {
    t[2 * i] = _mm512_unpacklo_pd(r[2 * i], r[2 * i + 1]);      // a0 b0 a2 b2 a4 b4 a6 b6
    t[2 * i + 1] = _mm512_unpackhi_pd(r[2 * i], r[2 * i + 1]);  // a1 b1 a3 b3 ...
  }
  const __m512i lo = _mm512_set_epi64(13, 12, 5, 4, 9, 8, 1, 0), hi = _mm512_set_epi64(15, 14, 7, 6, 11, 10, 3, 2);
  for (int i = 0; i < 2; ++i) {
    u[4 * i + 0] = _mm512_permutex2var_pd(t[4 * i + 0], lo, t[4 * i + 2]);  // a0 b0 c0 d0 a4 b4 c4 d4
    u[4 * i + 1] = _mm512_permutex2var_pd(t[4 * i + 1], lo, t[4 * i + 3]);
    u[4 * i + 2] = _mm512_permutex2var_pd(t[4 * i + 0], hi, t[4 * i + 2]);
    u[4 * i + 3] = _mm512_permutex2var_pd(t[4 * i + 1], hi, t[4 * i + 3]);
  }
  const __m512i lo4 = _mm512_set_epi64(11, 10, 9, 8, 3, 2, 1, 0), hi4 = _mm512_set_epi64(15, 14, 13, 12, 7, 6, 5, 4);
  for (int f = 0; f < 4; ++f) {
    r[f] = _mm512_permutex2var_pd(u[f], lo4, u[f + 4]);
    r[f + 4] = _mm512_permutex2var_pd(u[f], hi4, u[f + 4]);
  }
}
#endif

// f[S]: slot S of particles i .. i + 7 (or i + 3), from p's array for that
// slot; an unused slot 0.
template <class Reg, class Load, class Zero>
inline void load_slots(const Particles& p, std::size_t i, Load load, Zero zero, Reg (&f)[Record::kFields]) {
  [&]<int... S>(std::integer_sequence<int, S...>) {
    ((f[S] = Record::column<S>(p) ? load(Record::column<S>(p) + i) : zero()), ...);
  }(std::make_integer_sequence<int, Record::kFields>{});
}

// The records of particles [begin, end) of the calling thread's share,
// whose first particle is `first`, from p into `records` (the thread's,
// kernels/packed_particles.hpp): what PackedParticles::pack writes.
inline void write_records(const Particles& p, std::size_t first, std::size_t begin, std::size_t end,
                          double* records) {
  std::size_t i = begin;
#if defined(__AVX512F__)
  const auto load = [](const double* a) { return _mm512_loadu_pd(a); };
  const auto zero = [] { return _mm512_setzero_pd(); };
  for (; i + 8 <= end; i += 8) {
    __m512d f[Record::kFields];
    load_slots(p, i, load, zero, f);
    transpose8(f);
    for (int l = 0; l < 8; ++l) _mm512_store_pd(records + Record::kFields * (i - first + l), f[l]);
  }
#elif defined(__AVX2__)
  const auto load = [](const double* a) { return _mm256_loadu_pd(a); };
  const auto zero = [] { return _mm256_setzero_pd(); };
  for (; i + 4 <= end; i += 4) {
    __m256d f[Record::kFields];
    load_slots(p, i, load, zero, f);
    for (int h = 0; h < 8; h += 4) {  // slots h .. h + 3 of the 4 particles: a 4 x 4 transpose
      const __m256d a = _mm256_unpacklo_pd(f[h], f[h + 1]), b = _mm256_unpackhi_pd(f[h], f[h + 1]);
      const __m256d c = _mm256_unpacklo_pd(f[h + 2], f[h + 3]), d = _mm256_unpackhi_pd(f[h + 2], f[h + 3]);
      double* r = records + Record::kFields * (i - first) + h;
      _mm256_store_pd(r, _mm256_permute2f128_pd(a, c, 0x20));
      _mm256_store_pd(r + Record::kFields, _mm256_permute2f128_pd(b, d, 0x20));
      _mm256_store_pd(r + 2 * Record::kFields, _mm256_permute2f128_pd(a, c, 0x31));
      _mm256_store_pd(r + 3 * Record::kFields, _mm256_permute2f128_pd(b, d, 0x31));
    }
  }
#endif
  for (; i < end; ++i) PackedParticles::pack(p, i, records + Record::kFields * (i - first));
}

#pragma GCC diagnostic pop

}  // namespace
}  // namespace jamdem::JAMDEM_ISA_NS
