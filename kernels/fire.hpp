#pragma once
// The per-particle passes of FIRE energy minimisation (Bitzek et al., PRL 97,
// 170201, 2006, with the corrections of FIRE 2.0: Guenole et al., Comput.
// Mater. Sci. 175, 109584, 2020), on the calling thread's share, as the
// integration's passes are (kernels/integrate.hpp). The iteration that calls
// them is src/minimiser.cpp.
//
// FIRE's velocities are stored in the particles' ds arrays, as reduced
// velocities u = v / L (the minimisation has no time of its own to count
// displacements in): so a checkpoint taken in the middle of a minimisation
// holds them, and a resume continues it on the same bits.
//
// Sums over particles must not depend on the team or on the memory order
// (which depends on when lists were rebuilt): each particle's terms are
// stored at its id, and every thread adds them up in id order.
#include <cstddef>
#include <cstdint>

#include "kernels/neighbours.hpp"
#include "kernels/packed_particles.hpp"
#include "kernels/particles.hpp"

namespace jamdem {

// Each particle's terms of the FIRE sums, at its id.
struct FireTerms {
  AlignedVector<double> power;  // F . v
  AlignedVector<double> speed2;  // |v|^2
  AlignedVector<double> force2;  // |F|^2
  void resize(std::size_t n) {
    power.resize(n);
    speed2.resize(n);
    force2.resize(n);
  }
};

struct FireSums {
  double power = 0, speed2 = 0, force2 = 0;
  double force2_max = 0;  // the largest |F_i|^2
};

// The terms of the calling thread's share (forces in p.f, velocities L ds).
void fire_terms(const Particles& p, const Decomposition& threads, double L, FireTerms& terms);

// The sums of all terms, in id order: the same bits on every thread.
FireSums fire_sums(const FireTerms& terms);

// One FIRE move of the calling thread's share: first the velocity update
// (restart: the FIRE 2.0 back-step x -= tau v / 2, then v = 0; else the mixing
// v <- keep v + mix F), then the semi-implicit Euler step v += tau F / m,
// x += tau v. Publishes the share's exports into `packed`'s buffer `buffer`
// for the next force pass, and returns the largest squared reduced
// displacement since `list` was built (NaN when a position is not finite).
struct FireMove {
  bool restart = false;
  double keep = 1, mix = 0;  // v <- keep v + mix F (profile units)
  double tau = 0;            // FIRE's time step
};
double fire_move(Particles& p, const NeighbourList& list, const Decomposition& threads, PackedParticles& packed,
                 int buffer, double L, const FireMove& move);

}  // namespace jamdem
