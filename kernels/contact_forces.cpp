#include "kernels/contact_forces.hpp"

#include <algorithm>
#include <cmath>

namespace jamdem {

void ContactMeasurements::resize(std::size_t particles, std::size_t entries) {  // not a team function
  for (auto& v : virial) v.resize(particles);
  energy.resize(particles);
  overlap_sum.resize(particles);
  overlap_max.resize(particles);
  contacts.resize(particles);
  in_contact.resize(entries);
}

namespace {

// One list entry: the pair geometry and the force magnitude over distance.
struct PairContact {
  double x, y, z;   // r_ij = x_i - x_j (minimum image)
  double overlap;   // sigma_ij - r
  double f_over_r;  // |F| / r, zero when not touching
  bool touching;
};

inline PairContact pair_contact(double xi, double yi, double zi, double ui, double vi, double wi,
                                double ri, double sxj, double syj, double szj, double uj,
                                double vj, double wj, double dj, double L, double v_scale,
                                double k, double gamma) {
  PairContact c;
  c.x = L * minimum_image(xi - sxj);
  c.y = L * minimum_image(yi - syj);
  c.z = L * minimum_image(zi - szj);
  const double sigma = ri + 0.5 * dj;
  const double r2 = c.x * c.x + c.y * c.y + c.z * c.z;
  c.touching = r2 < sigma * sigma;
  const double r = std::sqrt(r2);
  c.overlap = sigma - r;
  // normal relative velocity times r: (v_i - v_j) . (x_i - x_j)
  const double vn_r = v_scale * ((ui - uj) * c.x + (vi - vj) * c.y + (wi - wj) * c.z);
  c.f_over_r = c.touching ? (k * c.overlap - gamma * vn_r / r) / r : 0.0;
  return c;
}

// Entries are processed in chunks: a vectorisable map computes each entry's
// force into a small buffer, then a scalar loop sums the buffer in list
// order. The sum order is therefore fixed by the list alone (no SIMD
// reduction reorders it), so forces are the same bits on any thread count,
// vector width or output cadence.
constexpr std::uint32_t kChunk = 64;

template <bool Measure>
void force_pass(Particles& p, const NeighbourList& list, const ContactLaw& law, double L, double dt,
                ContactMeasurements* m) {
  const std::size_t n = p.size();
  const double* __restrict sx = p.sx.data();
  const double* __restrict sy = p.sy.data();
  const double* __restrict sz = p.sz.data();
  const double* __restrict dsx = p.dsx.data();
  const double* __restrict dsy = p.dsy.data();
  const double* __restrict dsz = p.dsz.data();
  const double* __restrict diam = p.diameter.data();
  const std::uint32_t* __restrict nb = list.neighbour.data();
  const double k = law.stiffness, gamma = law.viscosity;
  const double v_scale = L / dt;  // reduced displacement per step -> velocity

#pragma omp for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    const double xi = sx[i], yi = sy[i], zi = sz[i];
    const double ui = dsx[i], vi = dsy[i], wi = dsz[i];
    const double ri = 0.5 * diam[i];
    double fx = 0, fy = 0, fz = 0;
    alignas(64) double bx[kChunk], by[kChunk], bz[kChunk];
    for (std::uint32_t begin = list.offset[i]; begin < list.offset[i + 1]; begin += kChunk) {
      const std::uint32_t count = std::min(kChunk, list.offset[i + 1] - begin);
      const std::uint32_t* __restrict js = nb + begin;
#pragma omp simd
      for (std::uint32_t c = 0; c < count; ++c) {
        const std::uint32_t j = js[c];
        const PairContact pc = pair_contact(xi, yi, zi, ui, vi, wi, ri, sx[j], sy[j], sz[j], dsx[j],
                                            dsy[j], dsz[j], diam[j], L, v_scale, k, gamma);
        bx[c] = pc.f_over_r * pc.x;
        by[c] = pc.f_over_r * pc.y;
        bz[c] = pc.f_over_r * pc.z;
      }
      for (std::uint32_t c = 0; c < count; ++c) {
        fx += bx[c];
        fy += by[c];
        fz += bz[c];
      }
    }
    p.fx[i] = fx;
    p.fy[i] = fy;
    p.fz[i] = fz;
    if constexpr (Measure) {
      double w[6] = {0, 0, 0, 0, 0, 0};
      double energy = 0, overlap_sum = 0, overlap_max = 0;
      std::uint32_t contacts = 0;
      for (std::uint32_t e = list.offset[i]; e < list.offset[i + 1]; ++e) {
        const std::uint32_t j = nb[e];
        const PairContact pc = pair_contact(xi, yi, zi, ui, vi, wi, ri, sx[j], sy[j], sz[j], dsx[j],
                                            dsy[j], dsz[j], diam[j], L, v_scale, k, gamma);
        m->in_contact[e] = pc.touching;
        if (!pc.touching) continue;
        const double h = 0.5 * pc.f_over_r;
        w[0] += h * pc.x * pc.x;
        w[1] += h * pc.y * pc.y;
        w[2] += h * pc.z * pc.z;
        w[3] += h * pc.x * pc.y;
        w[4] += h * pc.x * pc.z;
        w[5] += h * pc.y * pc.z;
        energy += 0.25 * k * pc.overlap * pc.overlap;
        overlap_sum += pc.overlap;
        overlap_max = std::max(overlap_max, pc.overlap);
        ++contacts;
      }
      for (int c = 0; c < 6; ++c) m->virial[c][i] = w[c];
      m->energy[i] = energy;
      m->overlap_sum[i] = overlap_sum;
      m->overlap_max[i] = overlap_max;
      m->contacts[i] = contacts;
    }
  }
}

}  // namespace

void compute_contact_forces(Particles& p, const NeighbourList& list, const ContactLaw& law,
                            double L, double dt, ContactMeasurements* measure) {
  if (measure) {
    force_pass<true>(p, list, law, L, dt, measure);
  } else {
    force_pass<false>(p, list, law, L, dt, nullptr);
  }
}

}  // namespace jamdem
