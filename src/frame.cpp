#include "src/frame.hpp"

namespace jamdem {

Frame frame_of(const Particles& p, const Velocities* v) {
  const std::vector<std::uint32_t> index = p.index_of_id();
  const std::size_t n = p.size();
  Frame f;
  for (int a = 0; a < 3; ++a) {
    f.position[a].resize(n);
    f.velocity[a].assign(n, 0.0);
  }
  for (std::size_t k = 0; k < n; ++k) {
    const std::uint32_t i = index[k];
    if (v) {
      f.position[0][k] = (p.sx[i] - p.dsx[i]) + p.imx[i];
      f.position[1][k] = (p.sy[i] - p.dsy[i]) + p.imy[i];
      f.position[2][k] = (p.sz[i] - p.dsz[i]) + p.imz[i];
      f.velocity[0][k] = v->x[i];
      f.velocity[1][k] = v->y[i];
      f.velocity[2][k] = v->z[i];
    } else {
      f.position[0][k] = p.sx[i] + p.imx[i];
      f.position[1][k] = p.sy[i] + p.imy[i];
      f.position[2][k] = p.sz[i] + p.imz[i];
    }
  }
  return f;
}

std::vector<double> diameters_of(const Particles& p) {
  std::vector<double> d(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) d[p.id[i]] = p.diameter[i];
  return d;
}

}  // namespace jamdem
