#include "kernels/integrate.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace jamdem {

namespace {

// Wrap a reduced coordinate back into [0, 1), counting the image crossed.
// s - 1 and s + 1 are exact here (Sterbenz), so wrapping loses nothing.
inline void wrap(double& s, std::int32_t& image) {
  if (s >= 1.0) {
    s -= 1.0;
    ++image;
  } else if (s < 0.0) {
    s += 1.0;
    --image;
    if (s >= 1.0) s = 0.0;  // s was -tiny: s + 1 rounded to 1
  }
}

template <bool Measure>
double step(Particles& p, PackedParticles& packed, const NeighbourList& list, double L, double dt, double gamma_b,
            Velocities* v) {
  const std::size_t n = p.size();
  const double dt2_over_L = dt * dt / L;
  const double v_scale = L / (2 * dt);
  double max2 = 0;
  bool finite = true;
#pragma omp for schedule(static) nowait
  for (std::size_t i = 0; i < n; ++i) {
    const double a = 0.5 * gamma_b * dt * p.inv_mass[i];
    const double keep = (1 - a) / (1 + a);
    const double push = p.inv_mass[i] * dt2_over_L / (1 + a);
    const double ux = keep * p.dsx[i] + push * p.fx[i];
    const double uy = keep * p.dsy[i] + push * p.fy[i];
    const double uz = keep * p.dsz[i] + push * p.fz[i];
    if constexpr (Measure) {
      v->x[i] = v_scale * (ux + p.dsx[i]);
      v->y[i] = v_scale * (uy + p.dsy[i]);
      v->z[i] = v_scale * (uz + p.dsz[i]);
    }
    p.dsx[i] = ux;
    p.dsy[i] = uy;
    p.dsz[i] = uz;
    p.sx[i] += ux;
    p.sy[i] += uy;
    p.sz[i] += uz;
    wrap(p.sx[i], p.imx[i]);
    wrap(p.sy[i], p.imy[i]);
    wrap(p.sz[i], p.imz[i]);
    double* r = packed.of(i);
    r[PackedParticles::kSx] = p.sx[i], r[PackedParticles::kSy] = p.sy[i], r[PackedParticles::kSz] = p.sz[i];
    r[PackedParticles::kDsx] = ux, r[PackedParticles::kDsy] = uy, r[PackedParticles::kDsz] = uz;
    const double dx = minimum_image(p.sx[i] - list.sx0[i]);
    const double dy = minimum_image(p.sy[i] - list.sy0[i]);
    const double dz = minimum_image(p.sz[i] - list.sz0[i]);
    const double d2 = dx * dx + dy * dy + dz * dz;
    finite &= std::isfinite(d2);
    max2 = std::max(max2, d2);
  }
  return finite ? max2 : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace

double integrate(Particles& p, PackedParticles& packed, const NeighbourList& list, double L, double dt,
                 double background_viscosity, Velocities* velocity) {
  return velocity ? step<true>(p, packed, list, L, dt, background_viscosity, velocity)
                  : step<false>(p, packed, list, L, dt, background_viscosity, nullptr);
}

}  // namespace jamdem
