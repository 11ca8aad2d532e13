#include "kernels/packed_particles.hpp"

namespace jamdem {

void PackedParticles::resize(const NeighbourList& list) {
  const std::size_t t = static_cast<std::size_t>(omp_get_thread_num());
#pragma omp single
  local.resize(static_cast<std::size_t>(omp_get_num_threads()));
  local[t].resize(kFields * (list.own().size() + list.ghosts[t].size()));
#pragma omp barrier
}

void PackedParticles::refresh(const Particles& p, const NeighbourList& list) {
  const std::size_t t = static_cast<std::size_t>(omp_get_thread_num());
  const ThreadShare own = list.own();
  const std::vector<std::uint32_t>& ghosts = list.ghosts[t];
  double* __restrict r = local[t].data();
  const auto copy = [&](std::size_t i, double* to) {
    to[kSx] = p.sx[i], to[kSy] = p.sy[i], to[kSz] = p.sz[i], to[kDiameter] = p.diameter[i];
    to[kDsx] = p.dsx[i], to[kDsy] = p.dsy[i], to[kDsz] = p.dsz[i], to[kFields - 1] = 0;
  };
  for (std::size_t i = own.begin; i < own.end; ++i) copy(i, r + kFields * (i - own.begin));
  r += kFields * own.size();
  for (std::size_t g = 0; g < ghosts.size(); ++g) copy(ghosts[g], r + kFields * g);
}

}  // namespace jamdem
