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
//                     std::size_t share_begin, const ForceConstants& constants, Particles& p);
// records: the calling thread's (kernels/packed_particles.hpp), share_begin:
// the first particle of its share; the forces of block b's particles go into p.fx, p.fy, p.fz.
#include "kernels/neighbours.hpp"
#include "kernels/packed_particles.hpp"

namespace jamdem {

struct ForceConstants {
  double L, v_scale, k, gamma;  // v_scale: reduced displacement per step -> velocity
};

}  // namespace jamdem
