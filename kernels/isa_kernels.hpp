#pragma once
// The kernels compiled once per ISA path, as each path's library declares
// them: in the namespace that JAMDEM_ISA_NS names (isa_avx512, isa_avx2,
// isa_x86_64, or isa_native for a -march=native build; CMakeLists.txt).
// Everything such a library defines outside the anonymous namespace lies in
// that namespace (tests/check_isa_symbols checks it): a function or template
// instance it defined under a shared name (std::vector code, an inline
// function of a header) could be picked by the linker for the baseline code
// too, and run instructions the CPU may lack.
#include "kernels/contact_forces.hpp"
#include "kernels/dispatch.hpp"
#include "kernels/integrate.hpp"

#ifndef JAMDEM_ISA_NS
#error "kernels/isa_kernels.hpp is for the per-ISA kernel libraries, compiled with -DJAMDEM_ISA_NS=..."
#endif

namespace jamdem::JAMDEM_ISA_NS {

// As jamdem::compute_contact_forces and jamdem::integrate, for this path.
void compute_contact_forces(PackedParticles& packed, Particles& p, const NeighbourList& list,
                            const Decomposition& threads, const ContactLaw& law, double L, double dt,
                            ContactMeasurements* measure, ForcePass pass);
double integrate(Particles& p, const NeighbourList& list, const Decomposition& threads, PackedParticles& packed,
                 int buffer, double L, double dt, double background_viscosity, Velocities* velocity,
                 double inv_mass_scale);
// As KernelTable::near_masks (kernels/near_masks.hpp).
void near_rows_of_block(const double* records, const NeighbourList& list, std::size_t b, std::size_t share_begin,
                        double L, double near_skin, std::uint8_t* near);
// As KernelTable::neighbours_in_range (kernels/neighbour_range.cpp).
std::size_t neighbours_in_range(const Particles& p, std::size_t i, const Candidates& candidates, double L,
                                double skin, std::uint64_t* keys, std::uint32_t* found);

extern const KernelTable kKernels;  // kernels/kernel_table.cpp

}  // namespace jamdem::JAMDEM_ISA_NS
