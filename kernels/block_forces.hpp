#pragma once
// What the force kernels of kernels/block_forces_*.hpp share. Each of those
// computes the forces of one block of the sliced lists (kernels/neighbours.hpp)
// with one SIMD lane per particle, the lanes stepping together through their
// k-th neighbours. Each lane sums its own particle's contacts in list (id)
// order, so the sum order is fixed by the list alone (no SIMD reduction
// reorders it): the same bits on any thread count, vector width or output
// cadence, and the same as a scalar loop. Every kernel performs
// pair_contact's operations (kernels/pair_contact.hpp) in its order, with no
// fused multiply-adds (-ffp-contract=off), so that every ISA path gives the
// same bits (tests/test_forces.cpp, tests/test_isa_paths.cpp).
//
// Each kernel is
//   void block_forces(const double* records, const NeighbourList& list, std::size_t b,
//                     std::size_t share_begin, const ForceConstants& constants,
//                     std::uint32_t prefetch_until, Particles& p);
// records: the calling thread's (kernels/packed_particles.hpp), share_begin:
// the first particle of its share; the forces of block b's particles go into
// p.fx, p.fy, p.fz. prefetch_until: 0, or the end of the calling thread's
// rows in list.sliced, up to which each kernel prefetches the records that
// rows kPrefetchRows ahead name (prefetch_rows below).
//
// Pair forces (every path; each thread chooses whether to use them,
// src/force_pass_choice.hpp). A full list computes each contact twice, once for each
// particle. The pair law gives the two exactly opposite terms: the minimum
// image, the relative displacement and their products change sign exactly,
// sigma and r^2 not at all, so particle j's term is particle i's negated,
// to the bit. So these kernels may compute each pair once, over the half
// lists (NeighbourList::half_sliced), into the pair's slot of the thread's
// buffer (PackedParticles::pair_force), and then sum each particle's slots,
// negated where the pair is listed under the other particle, in its full
// list's order (NeighbourList::pair_slot): the same sums as a full list's,
// for about half its arithmetic. Each thread does so for itself:
//   void pair_block_forces(const double* records, const NeighbourList& list, std::size_t b,
//                          std::size_t share_begin, const ForceConstants& constants,
//                          std::uint32_t prefetch_until, double* pair_force, std::uint32_t first_slot);
//   void sum_pair_forces(const NeighbourList& list, std::size_t b, const double* pair_force, Particles& p);
// the first writes half block b's pair forces (its rows in use,
// NeighbourList::half_row_begin/half_row_end) at their entries less
// first_slot, the second sums block b's. The buffer (32 bytes a pair) can
// outgrow the caches where the records fit in them, so each thread measures
// which pays (src/force_pass_choice.hpp).
//
// Measurements (every path): an output step's sums over each particle's
// contacts (kernels/contact_forces.cpp) take the pair law's parts of every
// entry of a block's built rows, whose row r of a lane is entry r of its
// particle's list:
//   void block_parts(const double* records, const NeighbourList& list, std::size_t b,
//                    std::size_t share_begin, const ForceConstants& constants, BlockParts& parts);
// writes them at r * kLanes + lane (PackedParticles::parts_of_mine gives
// room for the block's entries).
#include <cstdint>

#include "kernels/neighbours.hpp"
#include "kernels/packed_particles.hpp"

namespace jamdem {

struct ForceConstants {
  double L, v_scale, k, gamma;  // v_scale: reduced displacement per step -> velocity
};

}  // namespace jamdem

namespace jamdem::JAMDEM_ISA_NS {
namespace {

// Before rows [e, e + rows kLanes) of list.sliced: a prefetch of the
// records that the rows kPrefetchRows further on name, where those lie
// before `until` (0: none). A neighbour's record is a line that may lie
// outside the core's L2 (the Morton curve's jumps), and the force kernel
// waits on its first load; fetched 8 rows ahead, the line is there when the
// row comes. Where a thread's records fit in L2 the prefetches cost more
// than they save (bench/README.md, "Zen 1, and prefetching the neighbours'
// records"), so each thread measures which pays (src/force_pass_choice.hpp).
// A prefetch changes no value.
constexpr std::uint32_t kPrefetchRows = 8;

// The record offset (in doubles, as a sliced entry: NeighbourList) of the
// particle in lane l of a block whose lanes are lane[0 .. kLanes), of the
// calling thread's share from share_begin; a spare lane takes lane 0's.
inline std::uint32_t lane_record(const std::uint32_t* lane, std::uint32_t l, std::size_t share_begin) {
  const std::uint32_t i = lane[l] != NeighbourList::kNoParticle ? lane[l] : lane[0];
  return static_cast<std::uint32_t>(Record::kFields * (i - share_begin));
}

inline void prefetch_rows(const double* records, const std::uint32_t* sliced, std::uint32_t e, std::uint32_t rows,
                          std::uint32_t until) {
  const std::uint32_t from = e + kPrefetchRows * NeighbourList::kLanes, to = from + rows * NeighbourList::kLanes;
  if (to > until) return;
  for (std::uint32_t k = from; k < to; ++k) __builtin_prefetch(records + sliced[k]);
}

}  // namespace
}  // namespace jamdem::JAMDEM_ISA_NS
