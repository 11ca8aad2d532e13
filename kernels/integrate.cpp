#include "kernels/integrate.hpp"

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

template <bool Kinetic>
void step(Particles& p, double L, double dt, double gamma_b, double* kinetic) {
  const std::size_t n = p.size();
  const double dt2_over_L = dt * dt / L;
  const double v_scale = L / (2 * dt);
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    const double a = 0.5 * gamma_b * dt * p.inv_mass[i];
    const double keep = (1 - a) / (1 + a);
    const double push = p.inv_mass[i] * dt2_over_L / (1 + a);
    const double ux = keep * p.dsx[i] + push * p.fx[i];
    const double uy = keep * p.dsy[i] + push * p.fy[i];
    const double uz = keep * p.dsz[i] + push * p.fz[i];
    if constexpr (Kinetic) {
      const double vx = v_scale * (ux + p.dsx[i]);
      const double vy = v_scale * (uy + p.dsy[i]);
      const double vz = v_scale * (uz + p.dsz[i]);
      kinetic[i] = 0.5 * (vx * vx + vy * vy + vz * vz) / p.inv_mass[i];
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
  }
}

}  // namespace

void integrate(Particles& p, double L, double dt, double background_viscosity,
               AlignedVector<double>* kinetic) {
  if (kinetic) {
    kinetic->resize(p.size());
    step<true>(p, L, dt, background_viscosity, kinetic->data());
  } else {
    step<false>(p, L, dt, background_viscosity, nullptr);
  }
}

}  // namespace jamdem
