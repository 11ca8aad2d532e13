#include "kernels/packed_particles.hpp"

#include <algorithm>

namespace jamdem {

void PackedParticles::resize(const Particles& p, const NeighbourList& list, int buffer) {
  const std::size_t t = static_cast<std::size_t>(omp_get_thread_num()), team = list.ghosts.size();
#pragma omp single
  {
    local.resize(team);
    exports.resize(team);
    ghost_record.resize(team);
    record_of.resize(p.size());
  }
  local[t].resize(kFields * (list.own().size() + list.ghosts[t].size()));
  // This thread's exports: the particles of its share in any other thread's ghosts.
  const ThreadShare own = list.own();
  thread_local std::vector<std::uint8_t> wanted;
  wanted.assign(own.size(), 0);
  for (std::size_t u = 0; u < team; ++u)
    if (u != t)
      for (std::uint32_t j : list.ghosts[u])
        if (j >= own.begin && j < own.end) wanted[j - own.begin] = 1;
  exports[t].clear();
  for (std::size_t i = 0; i < own.size(); ++i)
    if (wanted[i]) exports[t].push_back(static_cast<std::uint32_t>(own.begin + i));
#pragma omp barrier
#pragma omp single
  {
    export_begin.assign(team + 1, 0);
    for (std::size_t u = 0; u < team; ++u) export_begin[u + 1] = export_begin[u] + exports[u].size();
    for (auto& b : published) b.resize(kFields * export_begin[team]);
  }
  for (std::size_t e = 0; e < exports[t].size(); ++e)
    record_of[exports[t][e]] = static_cast<std::uint32_t>(export_begin[t] + e);
  double* to = published[buffer].data() + kFields * export_begin[t];
  for (std::size_t e = 0; e < exports[t].size(); ++e) pack(p, exports[t][e], to + kFields * e);
#pragma omp barrier
  ghost_record[t].resize(list.ghosts[t].size());
  std::transform(list.ghosts[t].begin(), list.ghosts[t].end(), ghost_record[t].begin(),
                 [&](std::uint32_t j) { return record_of[j]; });
}

void PackedParticles::refresh(const Particles& p, const NeighbourList& list, int buffer) {
  const std::size_t t = static_cast<std::size_t>(omp_get_thread_num());
  const ThreadShare own = list.own();
  double* __restrict r = local[t].data();
  for (std::size_t i = own.begin; i < own.end; ++i) pack(p, i, r + kFields * (i - own.begin));
  r += kFields * own.size();
  const double* __restrict from = published[buffer].data();
  const std::vector<std::uint32_t>& source = ghost_record[t];
  for (std::size_t g = 0; g < source.size(); ++g)
    std::copy_n(from + std::size_t{kFields} * source[g], kFields, r + kFields * g);
}

}  // namespace jamdem
