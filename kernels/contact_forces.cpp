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
  c.touching = r2 < sigma * sigma && r2 > 0;  // r2 = 0: a padding entry (j = i)
  const double r = std::sqrt(r2);
  c.overlap = sigma - r;
  // normal relative velocity times r: (v_i - v_j) . (x_i - x_j)
  const double vn_r = v_scale * ((ui - uj) * c.x + (vi - vj) * c.y + (wi - wj) * c.z);
  c.f_over_r = c.touching ? (k * c.overlap - gamma * vn_r / r) / r : 0.0;
  return c;
}

// Forces run over blocks of kLanes particles with their lists in sliced-ELL
// form (kernels/neighbours.hpp): one SIMD lane per particle, the lanes
// stepping together through their k-th neighbours. Each lane sums its own
// particle's contacts in list (id) order, so the sum order is fixed by the
// list alone (no SIMD reduction reorders it): the same bits on any thread
// count, vector width or output cadence, and the same as a scalar loop.
template <bool Measure>
void force_pass(Particles& p, const NeighbourList& list, const ContactLaw& law, double L, double dt,
                ContactMeasurements* m) {
  constexpr std::uint32_t W = NeighbourList::kLanes;
  const std::size_t n = p.size();
  const double* __restrict sx = p.sx.data();
  const double* __restrict sy = p.sy.data();
  const double* __restrict sz = p.sz.data();
  const double* __restrict dsx = p.dsx.data();
  const double* __restrict dsy = p.dsy.data();
  const double* __restrict dsz = p.dsz.data();
  const double* __restrict diam = p.diameter.data();
  const double k = law.stiffness, gamma = law.viscosity;
  const double v_scale = L / dt;  // reduced displacement per step -> velocity
  const std::size_t blocks = list.block_offset.size() - 1;

#pragma omp for schedule(static)
  for (std::size_t b = 0; b < blocks; ++b) {
    alignas(64) double xi[W], yi[W], zi[W], ui[W], vi[W], wi[W], ri[W];
    alignas(64) double fx[W] = {}, fy[W] = {}, fz[W] = {};
    const std::uint32_t* lane = list.lane_particle.data() + b * W;
    for (std::uint32_t l = 0; l < W; ++l) {
      const std::uint32_t i = lane[l] != NeighbourList::kNoParticle ? lane[l] : lane[0];  // spare lanes copy lane 0
      xi[l] = sx[i], yi[l] = sy[i], zi[l] = sz[i];
      ui[l] = dsx[i], vi[l] = dsy[i], wi[l] = dsz[i];
      ri[l] = 0.5 * diam[i];
    }
    const std::uint32_t* __restrict js = list.sliced.data();
    for (std::uint32_t e = list.block_offset[b]; e < list.block_offset[b + 1]; e += W) {
#pragma omp simd aligned(fx, fy, fz : 64)
      for (std::uint32_t l = 0; l < W; ++l) {
        const std::uint32_t j = js[e + l];
        const PairContact pc = pair_contact(xi[l], yi[l], zi[l], ui[l], vi[l], wi[l], ri[l], sx[j], sy[j], sz[j],
                                            dsx[j], dsy[j], dsz[j], diam[j], L, v_scale, k, gamma);
        fx[l] += pc.f_over_r * pc.x;
        fy[l] += pc.f_over_r * pc.y;
        fz[l] += pc.f_over_r * pc.z;
      }
    }
    for (std::uint32_t l = 0; l < W && lane[l] != NeighbourList::kNoParticle; ++l) {
      p.fx[lane[l]] = fx[l];
      p.fy[lane[l]] = fy[l];
      p.fz[lane[l]] = fz[l];
    }
  }
  if constexpr (Measure) {
    const std::uint32_t* __restrict nb = list.neighbour.data();
#pragma omp for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      double w[6] = {0, 0, 0, 0, 0, 0};
      double energy = 0, overlap_sum = 0, overlap_max = 0;
      std::uint32_t contacts = 0;
      for (std::uint32_t e = list.offset[i]; e < list.offset[i + 1]; ++e) {
        const std::uint32_t j = nb[e];
        const PairContact pc = pair_contact(sx[i], sy[i], sz[i], dsx[i], dsy[i], dsz[i], 0.5 * diam[i], sx[j], sy[j],
                                            sz[j], dsx[j], dsy[j], dsz[j], diam[j], L, v_scale, k, gamma);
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
