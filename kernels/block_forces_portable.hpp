#pragma once
// Part of kernels/contact_forces.cpp (compiled for baseline x86-64), which
// includes it in the ISA's namespace: the force kernel as a loop that GCC
// vectorises (with SSE2).
#include <cstdint>

#include "kernels/block_forces.hpp"
#include "kernels/pair_contact.hpp"

namespace jamdem::JAMDEM_ISA_NS {
namespace {

constexpr std::uint32_t kLanes = NeighbourList::kLanes;

// The pair law over rows [begin, end) of `sliced` for the particles of
// `lane` (spare lanes copy lane 0): GCC vectorises the lane loop. Two rows
// go through it at once, for the reason given in kernels/lane_law.hpp;
// terms(e, rows, tx, ty, tz) then takes the forces f_over_r (x, y, z) of
// entries e ... e + rows kLanes - 1 on the lanes' particles.
template <class Terms>
void law_over_rows(const double* records, const std::uint32_t* lane, std::size_t share_begin,
                   const std::uint32_t* sliced, std::uint32_t begin, std::uint32_t end, const ForceConstants& constants,
                   std::uint32_t prefetch_until, Terms terms) {
  alignas(64) double tx[2 * kLanes], ty[2 * kLanes], tz[2 * kLanes];
  alignas(64) double own[Record::kFields][2 * kLanes];  // the lanes' fields, twice over for two rows
  for (std::uint32_t l = 0; l < 2 * kLanes; ++l)
    for (int f = 0; f < Record::kFields; ++f) own[f][l] = records[lane_record(lane, l % kLanes, share_begin) + f];
  const double* __restrict r = records;
  const std::uint32_t* __restrict js = sliced;
  const auto rows_at = [&](std::uint32_t e, std::uint32_t rows) {
    prefetch_rows(records, js, e, rows, prefetch_until);
#pragma omp simd aligned(tx, ty, tz : 64)
    for (std::uint32_t l = 0; l < rows * kLanes; ++l) {
      const std::size_t j = js[e + l];
      const PairContact pc =
          pair_contact(own[Record::sx][l], own[Record::sy][l], own[Record::sz][l], own[Record::dsx][l],
                       own[Record::dsy][l], own[Record::dsz][l], 0.5 * own[Record::diameter][l], r[j + Record::sx],
                       r[j + Record::sy], r[j + Record::sz], r[j + Record::dsx], r[j + Record::dsy],
                       r[j + Record::dsz], r[j + Record::diameter], constants.L, constants.v_scale, constants.k,
                       constants.gamma);
      tx[l] = pc.f_over_r * pc.x;
      ty[l] = pc.f_over_r * pc.y;
      tz[l] = pc.f_over_r * pc.z;
    }
    terms(e, rows, tx, ty, tz);
  };
  std::uint32_t e = begin;
  for (; e + 2 * kLanes <= end; e += 2 * kLanes) rows_at(e, 2);
  if (e < end) rows_at(e, 1);
}

// The lanes' sums into their particles' p.fx, p.fy, p.fz.
void store_lane_sums(const std::uint32_t* lane, const double* fx, const double* fy, const double* fz, Particles& p) {
  for (std::uint32_t l = 0; l < kLanes && lane[l] != NeighbourList::kNoParticle; ++l) {
    p.fx[lane[l]] = fx[l];
    p.fy[lane[l]] = fy[l];
    p.fz[lane[l]] = fz[l];
  }
}

void block_forces(const double* records, const NeighbourList& list, std::size_t b, std::size_t share_begin,
                  const ForceConstants& constants, std::uint32_t prefetch_until, Particles& p) {
  alignas(64) double fx[kLanes] = {}, fy[kLanes] = {}, fz[kLanes] = {};
  const std::uint32_t* lane = list.lane_particle.data() + b * kLanes;
  law_over_rows(records, lane, share_begin, list.sliced.data(), list.block_offset[b], list.row_end[b],
                constants, prefetch_until,
                [&](std::uint32_t, std::uint32_t rows, const double* tx, const double* ty, const double* tz) {
                  for (std::uint32_t row = 0; row < rows; ++row)  // row by row, in order
                    for (std::uint32_t l = 0; l < kLanes; ++l)
                      fx[l] += tx[row * kLanes + l], fy[l] += ty[row * kLanes + l], fz[l] += tz[row * kLanes + l];
                });
  store_lane_sums(lane, fx, fy, fz, p);
}

// Pair forces: half block b's pairs into their slots (entry - first_slot)
// of pair_force, (x, y, z, 0) each.
void pair_block_forces(const double* records, const NeighbourList& list, std::size_t b, std::size_t share_begin,
                       const ForceConstants& constants, std::uint32_t prefetch_until, double* pair_force,
                       std::uint32_t first_slot) {
  law_over_rows(records, list.half_lane_particle.data() + b * kLanes, share_begin, list.half_sliced.data(),
                list.half_row_begin[b], list.half_row_end[b], constants, prefetch_until,
                [&](std::uint32_t e, std::uint32_t rows, const double* tx, const double* ty, const double* tz) {
                  double* out = pair_force + 4 * std::size_t{e - first_slot};
                  for (std::uint32_t l = 0; l < rows * kLanes; ++l)
                    out[4 * l] = tx[l], out[4 * l + 1] = ty[l], out[4 * l + 2] = tz[l];
                });
}

// Each lane's sum of its pair forces, in its list order, into p.fx, p.fy, p.fz.
void sum_pair_forces(const NeighbourList& list, std::size_t b, const double* pair_force, Particles& p) {
  alignas(64) double fx[kLanes] = {}, fy[kLanes] = {}, fz[kLanes] = {};
  const std::uint32_t* lane = list.lane_particle.data() + b * kLanes;
  const std::uint32_t* slot = list.pair_slot.data();
  for (std::uint32_t e = list.block_offset[b]; e < list.row_end[b]; e += kLanes)
    for (std::uint32_t l = 0; l < kLanes; ++l) {
      const std::uint32_t s = slot[e + l];
      const double* f = pair_force + 4 * std::size_t{s & ~NeighbourList::kPairSign};
      const bool negate = s & NeighbourList::kPairSign;  // a negation is exact: the other particle's term
      fx[l] += negate ? -f[0] : f[0], fy[l] += negate ? -f[1] : f[1], fz[l] += negate ? -f[2] : f[2];
    }
  store_lane_sums(lane, fx, fy, fz, p);
}

// Measurements: the parts of block b's built rows, entry by entry.
void block_parts(const double* records, const NeighbourList& list, std::size_t b, std::size_t share_begin,
                 const ForceConstants& constants, BlockParts& parts) {
  const std::uint32_t* lane = list.built_lane_particle.data() + b * kLanes;
  const std::uint32_t begin = list.block_offset[b], end = list.block_offset[b + 1];
  for (std::uint32_t l = 0; l < kLanes; ++l) {
    const double* i = records + lane_record(lane, l, share_begin);
    for (std::uint32_t e = begin + l; e < end; e += kLanes) {
      const double* j = records + list.built_sliced[e];
      const PairContact pc = pair_contact(i[Record::sx], i[Record::sy], i[Record::sz], i[Record::dsx], i[Record::dsy],
                                          i[Record::dsz], 0.5 * i[Record::diameter], j[Record::sx], j[Record::sy],
                                          j[Record::sz], j[Record::dsx], j[Record::dsy], j[Record::dsz],
                                          j[Record::diameter], constants.L, constants.v_scale, constants.k,
                                          constants.gamma);
      const std::size_t at = e - begin;
      parts.x[at] = pc.x, parts.y[at] = pc.y, parts.z[at] = pc.z;
      parts.overlap[at] = pc.overlap, parts.f_over_r[at] = pc.f_over_r, parts.touching[at] = pc.touching;
    }
  }
}

}  // namespace
}  // namespace jamdem::JAMDEM_ISA_NS
