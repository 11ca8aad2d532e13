#pragma once
// Run-time dispatch of the hot kernels (issue 15): one binary holds the force
// pass, the integration and the neighbour build's distance test
// (kernels/contact_forces.cpp, kernels/integrate.cpp, kernels/neighbour_range.cpp)
// compiled for several instruction sets, each into its own namespace
// (kernels/isa_kernels.hpp), and jamdem::compute_contact_forces and
// jamdem::integrate call the path chosen once, at start: the one the
// environment variable JAMDEM_ISA names, else the best this CPU runs. Every
// path gives the same bits (tests/test_isa_paths.cpp), so a run may move
// between paths, and between machines, at any checkpoint.
//
// The default build holds "avx512" (x86-64-v4), "avx2" (x86-64-v3) and
// "x86-64" (baseline); the rest of the engine is baseline x86-64. A
// -DJAMDEM_NATIVE=ON build holds one path, "native", and is for its build
// machine only (src/cpu_check.cpp refuses another CPU).
#include <span>
#include <string>

#include "kernels/candidates.hpp"
#include "kernels/contact_forces.hpp"
#include "kernels/integrate.hpp"

namespace jamdem {

// One path's kernels.
struct KernelTable {
  void (*compute_contact_forces)(PackedParticles&, Particles&, const NeighbourList&, const Decomposition&,
                                 const ContactLaw&, double, double, ContactMeasurements*, ForcePass);
  double (*integrate)(Particles&, const NeighbourList&, const Decomposition&, PackedParticles&, int, double, double,
                      double, Velocities*, double);
  // A neighbour build's distance test (kernels/neighbours.cpp): of
  // particle i's candidates j, those with j != i and r_ij < sigma_ij +
  // skin, in id order, into `found`; returns how many. `found` has room
  // for candidates.count, `keys` for NeighbourList::kLanes more.
  std::size_t (*neighbours_in_range)(const Particles& p, std::size_t i, const Candidates& candidates, double L,
                                     double skin, std::uint64_t* keys, std::uint32_t* found);
  // Near rows' distance test (kernels/near_masks.hpp): bit l of near[r],
  // whether lane l's entry in built row r of block b lies within near_skin.
  void (*near_masks)(const double* records, const NeighbourList& list, std::size_t b, std::size_t share_begin,
                     double L, double near_skin, std::uint8_t* near);
};

struct IsaPath {
  const char* name;  // what JAMDEM_ISA takes: "avx512", "avx2", "x86-64", or "native"
  const char* arch;  // the -march its kernels were compiled with
  const KernelTable* kernels;
};

// The paths this binary holds, best first.
std::span<const IsaPath> isa_paths();

// The instructions `path` needs that this CPU lacks, space-separated ("" if
// none). JAMDEM_TEST_CPU_LACKS=FEATURE (e.g. avx512f) pretends the CPU lacks
// FEATURE, for the tests of the choice and of its refusals.
std::string missing_instructions(const IsaPath& path);

// The path in use. Chosen at the first call (src/cpu_check.cpp makes it
// before main): JAMDEM_ISA's, else the first of isa_paths() this CPU runs. A
// JAMDEM_ISA naming no path of this binary, or one this CPU cannot run,
// ends the process there with exit status 2 and a message that says why.
const IsaPath& active_isa();

// The path in use and how it was chosen, for logs and output attributes,
// e.g. "avx2 (x86-64-v3 kernels, the best this CPU runs)".
std::string isa_in_use();

// Tests: use `path` (one this CPU runs) from now on; not while a team runs.
void use_isa(const IsaPath& path);

}  // namespace jamdem
