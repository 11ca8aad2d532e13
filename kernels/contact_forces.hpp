#pragma once
// Linear spring-dashpot normal contact forces between frictionless spheres
// (SPEC section 3): F_ij = (k_n delta - gamma_n v_n) n, n = (x_i - x_j) / r,
// for delta = (d_i + d_j)/2 - r > 0. Nothing clamps the force at the end of a
// collision.
//
// Velocities in the dashpot are the half-step non-affine velocities
// v(t - dt/2) = L ds / dt, the only ones known before the positions move.
// The lag shifts the contact's effective stiffness by a factor 1 + eta dt
// (eta = gamma_n / 2 m_12): 0.3 % at dt = t_c/50 for the paper's material,
// and it vanishes linearly with dt (tests/test_two_spheres.cpp measures it).
//
// At output steps the same pass also records what the observables need, so
// the stress and contact network cannot drift from the forces.
#include <cstdint>
#include <vector>

#include "kernels/neighbours.hpp"
#include "kernels/packed_particles.hpp"
#include "kernels/particles.hpp"

namespace jamdem {

struct ContactLaw {
  double stiffness = 0;  // k_n, force per overlap
  double viscosity = 0;  // gamma_n, force per normal relative velocity
};

// Per-particle sums over the particle's contacts (each contact is seen by
// both its particles: pair quantities are halved so that plain sums over
// particles give totals).
struct ContactMeasurements {
  AlignedVector<double> virial[6];  // xx yy zz xy xz yz of (1/2) f_ij (x) r_ij
  AlignedVector<double> energy;     // (1/2) of (1/2) k delta^2
  AlignedVector<double> overlap_sum;
  AlignedVector<double> overlap_max;
  AlignedVector<std::uint32_t> contacts;
  std::vector<std::uint8_t> in_contact;  // per neighbour-list entry

  void resize(std::size_t particles, std::size_t entries);
};

// How a force pass goes. No value depends on it, only the speed.
struct ForcePass {
  bool prefetch = false;  // prefetch the records of the rows ahead (kernels/block_forces.hpp)
  bool pairs = false;     // each pair once (kernels/block_forces.hpp, "Pair forces"): where the path has it
};

// Forces into p.fx, p.fy, p.fz, from the calling thread's records in
// `packed` (sized for `threads` by PackedParticles::resize and refreshed
// from p and published buffer `buffer`, PackedParticles::refresh). A team function, on the team that built `list` and
// `threads` (kernels/decomposition.hpp): call it
// from every thread of a parallel region (or from serial code, for one
// thread). Each thread computes its own share and does not wait for the
// others. `measure`, when given, must be sized to the particles and the
// list's entries (that pass, too, reads only the thread's records). `pass`: how the kernel
// goes (ForcePass); no value depends on it, only the speed
// (src/force_pass_choice.hpp chooses).
void compute_contact_forces(PackedParticles& packed, Particles& p, const NeighbourList& list,
                            const Decomposition& threads, const ContactLaw& law, double L, double dt,
                            ContactMeasurements* measure = nullptr, ForcePass pass = {});

}  // namespace jamdem
