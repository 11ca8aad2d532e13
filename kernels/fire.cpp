#include "kernels/fire.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "kernels/move_helpers.hpp"

namespace jamdem {

void fire_terms(const Particles& p, const Decomposition& threads, double L, FireTerms& terms) {
  const ThreadShare mine = threads.this_thread();
  for (std::size_t i = mine.begin; i < mine.end; ++i) {
    const double vx = L * p.dsx[i], vy = L * p.dsy[i], vz = L * p.dsz[i];
    const std::uint32_t id = p.id[i];
    terms.power[id] = p.fx[i] * vx + p.fy[i] * vy + p.fz[i] * vz;
    terms.speed2[id] = vx * vx + vy * vy + vz * vz;
    terms.force2[id] = p.fx[i] * p.fx[i] + p.fy[i] * p.fy[i] + p.fz[i] * p.fz[i];
  }
}

FireSums fire_sums(const FireTerms& terms) {
  FireSums s;
  for (std::size_t id = 0; id < terms.power.size(); ++id) {
    s.power += terms.power[id];
    s.speed2 += terms.speed2[id];
    s.force2 += terms.force2[id];
    // NaN wins: a force that is not finite must not look converged
    s.force2_max = std::isnan(terms.force2[id]) ? terms.force2[id] : std::max(s.force2_max, terms.force2[id]);
  }
  return s;
}

double fire_move(Particles& p, const NeighbourList& list, const Decomposition& threads, PackedParticles& packed,
                 int buffer, double L, const FireMove& m) {
  const ThreadShare mine = threads.this_thread();
  const double mix = m.mix / L;  // on the reduced velocity
  double max2 = 0, poison = 0;
  for (std::size_t i = mine.begin; i < mine.end; ++i) {
    double* s[3] = {&p.sx[i], &p.sy[i], &p.sz[i]};
    double* u[3] = {&p.dsx[i], &p.dsy[i], &p.dsz[i]};
    std::int32_t* image[3] = {&p.imx[i], &p.imy[i], &p.imz[i]};
    const double f[3] = {p.fx[i], p.fy[i], p.fz[i]};
    const double kick = m.tau * p.inv_mass[i] / L;
    for (int a = 0; a < 3; ++a) {
      double x = *s[a], v = *u[a];
      if (m.restart) {
        x -= 0.5 * m.tau * v;
        v = 0;
      } else {
        v = m.keep * v + mix * f[a];
      }
      v += kick * f[a];
      x += m.tau * v;
      wrap(x, *image[a]);
      *s[a] = x;
      *u[a] = v;
    }
    const double d2 = moved2_since_build(p.sx[i], p.sy[i], p.sz[i], list.sx0[i], list.sy0[i], list.sz0[i]);
    poison += 0.0 * d2;
    max2 = std::max(max2, d2);
  }
  publish_exports(p, threads, packed, buffer);
  return poison == 0 ? max2 : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace jamdem
