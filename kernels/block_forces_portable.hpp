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

// Block b: GCC vectorises the lane loop. Two rows go through it at once,
// for the reason given in kernels/lane_law.hpp; their terms are then added
// row by row, in order.
void block_forces(const double* records, const NeighbourList& list, std::size_t b, std::size_t share_begin,
                  const ForceConstants& constants, std::uint32_t prefetch_until, Particles& p) {
  alignas(64) double fx[kLanes] = {}, fy[kLanes] = {}, fz[kLanes] = {};
  alignas(64) double tx[2 * kLanes], ty[2 * kLanes], tz[2 * kLanes];
  alignas(64) double own[Record::kFields][2 * kLanes];  // the lanes' fields, twice over for two rows
  const std::uint32_t* lane = list.lane_particle.data() + b * kLanes;
  for (std::uint32_t l = 0; l < 2 * kLanes; ++l) {
    // spare lanes copy lane 0
    const std::uint32_t i = lane[l % kLanes] != NeighbourList::kNoParticle ? lane[l % kLanes] : lane[0];
    for (int f = 0; f < Record::kFields; ++f) own[f][l] = records[Record::kFields * (i - share_begin) + f];
  }
  const double* __restrict r = records;
  const std::uint32_t* __restrict js = list.sliced.data();
  const auto add_rows = [&](std::uint32_t e, std::uint32_t rows) {
    prefetch_rows(records, js, e, rows, prefetch_until);
#pragma omp simd aligned(tx, ty, tz : 64)
    for (std::uint32_t l = 0; l < rows * kLanes; ++l) {
      const std::size_t j = std::size_t{Record::kFields} * js[e + l];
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
    for (std::uint32_t row = 0; row < rows; ++row)
      for (std::uint32_t l = 0; l < kLanes; ++l)
        fx[l] += tx[row * kLanes + l], fy[l] += ty[row * kLanes + l], fz[l] += tz[row * kLanes + l];
  };
  std::uint32_t e = list.block_offset[b];
  const std::uint32_t end = list.block_offset[b + 1];
  for (; e + 2 * kLanes <= end; e += 2 * kLanes) add_rows(e, 2);
  if (e < end) add_rows(e, 1);
  for (std::uint32_t l = 0; l < kLanes && lane[l] != NeighbourList::kNoParticle; ++l) {
    p.fx[lane[l]] = fx[l];
    p.fy[lane[l]] = fy[l];
    p.fz[lane[l]] = fz[l];
  }
}

}  // namespace
}  // namespace jamdem::JAMDEM_ISA_NS
