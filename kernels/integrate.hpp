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
#include "kernels/particles.hpp"

namespace jamdem {

// Advance positions by one step. When `kinetic` is given, also store each
// particle's non-affine kinetic energy (1/2) m v(t)^2.
void integrate(Particles& p, double L, double dt, double background_viscosity,
               AlignedVector<double>* kinetic = nullptr);

}  // namespace jamdem
