#include "src/prepare.hpp"

#include <algorithm>
#include <numbers>
#include <numeric>
#include <stdexcept>
#include <vector>

namespace jamdem {

double solid_volume(const Particles& p) {
  double v = 0;
  for (std::uint32_t i : p.index_of_id()) v += std::numbers::pi / 6 * p.diameter[i] * p.diameter[i] * p.diameter[i];
  return v;  // summed in id order: the same bits in any memory order
}

double third_moment(const Particles& p) {
  double m1 = 0, m3 = 0;
  for (double d : p.diameter) {
    m1 += d;
    m3 += d * d * d;
  }
  const double n = static_cast<double>(p.size());
  m1 /= n;
  return m3 / n / (m1 * m1 * m1);
}

namespace {

void draw_diameters(const Scene& s, Random& rng, Particles& p) {
  const double lo = s.d_min(), hi = s.d_max();
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (s.distribution == "bidisperse")
      p.diameter[i] = i % 2 ? hi : lo;
    else
      p.diameter[i] = lo + (hi - lo) * rng.uniform();
    p.inv_mass[i] = 1.0 / sphere_mass(s.material.density, p.diameter[i]);
  }
}

// Random sequential addition, largest spheres first, on a cell grid of
// cells at least d_max wide.
void place(Particles& p, double L, Random& rng) {
  const std::size_t n = p.size();
  const double dmax = *std::max_element(p.diameter.begin(), p.diameter.end());
  const int g = std::max(1, static_cast<int>(L / dmax));
  std::vector<std::vector<std::uint32_t>> cells(static_cast<std::size_t>(g) * g * g);
  auto cell = [g](double s) { return std::min(g - 1, static_cast<int>(s * g)); };
  std::vector<std::uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::uint32_t a, std::uint32_t b) { return p.diameter[a] > p.diameter[b]; });
  constexpr int kAttempts = 100000;
  for (std::uint32_t i : order) {
    bool placed = false;
    for (int attempt = 0; attempt < kAttempts && !placed; ++attempt) {
      const double x = rng.uniform(), y = rng.uniform(), z = rng.uniform();
      const int cx = cell(x), cy = cell(y), cz = cell(z);
      const int reach = g >= 3 ? 1 : 0;
      bool overlaps = false;
      auto check_cell = [&](int ix, int iy, int iz) {
        for (std::uint32_t j : cells[(static_cast<std::size_t>(iz) * g + iy) * g + ix]) {
          const double dx = L * minimum_image(x - p.sx[j]), dy = L * minimum_image(y - p.sy[j]),
                       dz = L * minimum_image(z - p.sz[j]);
          const double sigma = 0.5 * (p.diameter[i] + p.diameter[j]);
          if (dx * dx + dy * dy + dz * dz < sigma * sigma) return true;
        }
        return false;
      };
      if (reach == 0) {
        for (int c = 0; c < g * g * g && !overlaps; ++c) overlaps = check_cell(c % g, (c / g) % g, c / (g * g));
      } else {
        for (int dz = -1; dz <= 1 && !overlaps; ++dz)
          for (int dy = -1; dy <= 1 && !overlaps; ++dy)
            for (int dx = -1; dx <= 1 && !overlaps; ++dx)
              overlaps = check_cell((cx + dx + g) % g, (cy + dy + g) % g, (cz + dz + g) % g);
      }
      if (overlaps) continue;
      p.sx[i] = x;
      p.sy[i] = y;
      p.sz[i] = z;
      cells[(static_cast<std::size_t>(cz) * g + cy) * g + cx].push_back(i);
      placed = true;
    }
    if (!placed)
      throw ProfileError("could not place sphere " + std::to_string(i) + " without overlap after " +
                         std::to_string(kAttempts) +
                         " tries: protocol.phi_prepare is too dense for random placement; use 0.3 or less");
  }
}

}  // namespace

State prepare(const Profile& profile) {
  const Scene& s = profile.scene;
  State st;
  st.rng = Random(s.seed);
  Particles& p = st.particles;
  p.resize(static_cast<std::size_t>(s.particles));
  draw_diameters(s, st.rng, p);
  const double L = box_for_phi(solid_volume(p), profile.protocol.phi_prepare);
  place(p, L, st.rng);

  // Random velocities whose head-on collisions overlap by about 1% of <d>:
  // (1/2) m12 v^2 = (1/2) k delta^2 with m12 of two mean spheres.
  const double m12 = sphere_mass(s.material.density, s.mean_diameter) / 2;
  const double v0 = 0.01 * s.mean_diameter * std::sqrt(s.material.stiffness / m12);
  const std::size_t n = p.size();
  std::vector<double> vx(n), vy(n), vz(n);
  double px = 0, py = 0, pz = 0, mass = 0;
  for (std::size_t i = 0; i < n; ++i) {
    vx[i] = v0 * st.rng.normal();
    vy[i] = v0 * st.rng.normal();
    vz[i] = v0 * st.rng.normal();
    const double m = 1 / p.inv_mass[i];
    px += m * vx[i];
    py += m * vy[i];
    pz += m * vz[i];
    mass += m;
  }
  const double dt = profile.prepare_dt();  // the first phase's
  for (std::size_t i = 0; i < n; ++i) {  // zero total momentum
    p.dsx[i] = (vx[i] - px / mass) * dt / L;
    p.dsy[i] = (vy[i] - py / mass) * dt / L;
    p.dsz[i] = (vz[i] - pz / mass) * dt / L;
  }
  st.phase_start_box = L;
  return st;
}

}  // namespace jamdem
