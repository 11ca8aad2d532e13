// Compiled once per ISA path (CMakeLists.txt, jamdem_isa_kernels), into the
// namespace JAMDEM_ISA_NS names; kernels/dispatch.cpp calls the one the CPU
// runs best.
#include "kernels/integrate.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "kernels/isa_kernels.hpp"
#include "kernels/move_helpers.hpp"
#include "kernels/records_simd.hpp"

namespace jamdem::JAMDEM_ISA_NS {

namespace {

// A particle without contacts (a rattler) loses its velocity to the
// background damping geometrically, ds -> keep ds a step. Left alone, its ds
// would pass into the subnormal range (below 2^-1022) and stay there for 1e5
// steps and more, where arithmetic takes microcode assists on many x86 cores
// (issue 15: campaigns at half speed). So the integration sets a displacement
// below kAtRest to exactly 0: by the arithmetic alone, so alike on every
// thread count, ISA path and resume (FTZ/DAZ modes would have to be set on
// every thread of every team, and exist on some machines only).
// kAtRest = 2^-511, the square root of the smallest normal: a displacement at
// or above it, times another or times any factor of at least 2^-511 (keep,
// L/dt, the dashpot's gamma, in any sane units), is normal. And it is far
// below what a position resolves: for s >= 2^-458 half an ulp is at least
// 2^-511, so s + ds rounds back to s, and the flush moves no particle.
constexpr double kAtRest = 0x1p-511;
inline double at_rest_to_zero(double ds) { return std::abs(ds) < kAtRest ? 0.0 : ds; }

template <bool Measure>
double step(Particles& p, const NeighbourList& list, const Decomposition& threads, PackedParticles& packed, int buffer,
            double L, double dt, double gamma_b, Velocities* v, double inv_mass_scale) {
  const double dt2_over_L = dt * dt / L;
  const double v_scale = L / (2 * dt);
  double max2 = 0;
  double poison = 0;
  double* __restrict sx = p.sx.data();
  double* __restrict sy = p.sy.data();
  double* __restrict sz = p.sz.data();
  double* __restrict dsx = p.dsx.data();
  double* __restrict dsy = p.dsy.data();
  double* __restrict dsz = p.dsz.data();
  std::int32_t* __restrict imx = p.imx.data();
  std::int32_t* __restrict imy = p.imy.data();
  std::int32_t* __restrict imz = p.imz.data();
  const double* __restrict fx = p.fx.data();
  const double* __restrict fy = p.fy.data();
  const double* __restrict fz = p.fz.data();
  const double* __restrict inv_mass = p.inv_mass.data();
  const double* __restrict sx0 = list.sx0.data();
  const double* __restrict sy0 = list.sy0.data();
  const double* __restrict sz0 = list.sz0.data();
  // This thread's share of the particles (kernels/decomposition.hpp), as
  // SIMD loops with their own reductions, a chunk at a time, each chunk's
  // records written while its fields are in L1. The largest displacement
  // does not depend on the order the maxima are taken in (d2 >= 0, never
  // -0); `poison` sums 0 d2, which is 0 unless some d2 is not finite, in any
  // order.
  const ThreadShare mine = threads.this_thread();
  double* records = packed.records_of_mine();
  constexpr std::size_t kChunk = 256;  // 14 kB of the fields a record holds
  for (std::size_t c = mine.begin; c < mine.end; c += kChunk) {
    const std::size_t c_end = std::min(mine.end, c + kChunk);
#pragma omp simd reduction(max : max2) reduction(+ : poison)
    for (std::size_t i = c; i < c_end; ++i) {
      const double inv_m = inv_mass[i] * inv_mass_scale;
      const double a = 0.5 * gamma_b * dt * inv_m;
      const double keep = (1 - a) / (1 + a);
      const double push = inv_m * dt2_over_L / (1 + a);
      const double ux = at_rest_to_zero(keep * dsx[i] + push * fx[i]);
      const double uy = at_rest_to_zero(keep * dsy[i] + push * fy[i]);
      const double uz = at_rest_to_zero(keep * dsz[i] + push * fz[i]);
      if constexpr (Measure) {
        v->x[i] = v_scale * (ux + dsx[i]);
        v->y[i] = v_scale * (uy + dsy[i]);
        v->z[i] = v_scale * (uz + dsz[i]);
      }
      double x = sx[i] + ux, y = sy[i] + uy, z = sz[i] + uz;
      wrap(x, imx[i]);
      wrap(y, imy[i]);
      wrap(z, imz[i]);
      dsx[i] = ux, dsy[i] = uy, dsz[i] = uz;
      sx[i] = x, sy[i] = y, sz[i] = z;
      const double d2 = moved2_since_build(x, y, z, sx0[i], sy0[i], sz0[i]);
      poison += 0.0 * d2;
      max2 = std::max(max2, d2);
    }
    write_records(p, mine.begin, c, c_end, records);
  }
  // Then its exports' new records, for the other threads' next force pass.
  publish_exports(p, threads, packed, buffer);
  return poison == 0 ? max2 : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace

double integrate(Particles& p, const NeighbourList& list, const Decomposition& threads, PackedParticles& packed,
                 int buffer, double L, double dt, double background_viscosity, Velocities* velocity,
                 double inv_mass_scale) {
  return velocity ? step<true>(p, list, threads, packed, buffer, L, dt, background_viscosity, velocity, inv_mass_scale)
                  : step<false>(p, list, threads, packed, buffer, L, dt, background_viscosity, nullptr, inv_mass_scale);
}

}  // namespace jamdem::JAMDEM_ISA_NS
