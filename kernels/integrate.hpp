#pragma once
// Verlet step in the co-deforming frame (SPEC section 4), in reduced
// coordinates and summed form:
//
//   x(t+dt) = 2 x(t) - x(t-dt) + (f/m) dt^2 - (gamma_b/m) v(t) dt^2,
//   v(t)    = (x(t+dt) - x(t-dt)) / (2 dt),
//
// with x = L s. The background damping uses the central velocity v(t)
// itself; being linear, it is solved exactly (a = gamma_b dt / 2m):
//
//   ds(t+dt) = ((1 - a) ds(t) + f dt^2 / (m L)) / (1 + a).
//
// The affine step (SPEC 4.4) is then only L <- L exp(edot dt), done by the
// caller: reduced positions do not change under it.
#include "kernels/neighbours.hpp"
#include "kernels/packed_particles.hpp"
#include "kernels/particles.hpp"

namespace jamdem {

// Non-affine central velocities v(t) of a measured step, in memory order.
struct Velocities {
  AlignedVector<double> x, y, z;
  void resize(std::size_t n) {
    x.resize(n);
    y.resize(n);
    z.resize(n);
  }
};

// Advance positions by one step. When `velocity` is given (sized to the
// particles), also store each particle's non-affine velocity v(t). Every
// inverse mass is taken times `inv_mass_scale` (growth-driven compression:
// masses grow with the diameters, src/engine.hpp; 1 is exact, no bit moves). Returns,
// for the particles of the calling thread, the largest squared reduced
// displacement since `list` was built (NaN when a position is not finite):
// the input of the rebuild rule and of blow-up detection, at no extra pass
// over memory.
//
// Each thread also writes its share's new records into its own records in
// `packed` (so that the next force pass needs only PackedParticles::
// refresh_ghosts) and publishes its exports' into `packed`'s buffer
// `buffer`, the one the next step's force pass reads. `packed` must be
// sized for `threads` (PackedParticles::resize).
//
// A team function: call it from every thread of a parallel region (or from
// serial code, for one thread). Each thread moves its own share; it does not
// wait for the other threads.
double integrate(Particles& p, const NeighbourList& list, const Decomposition& threads, PackedParticles& packed,
                 int buffer, double L, double dt, double background_viscosity, Velocities* velocity = nullptr,
                 double inv_mass_scale = 1.0);

}  // namespace jamdem
