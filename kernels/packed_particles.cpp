#include "kernels/packed_particles.hpp"

#include <algorithm>
#include <cstring>

namespace jamdem {

void PackedParticles::resize(const Particles& p, const Decomposition& threads, int buffer) {
  const std::size_t t = static_cast<std::size_t>(omp_get_thread_num()), team = threads.ghosts.size();
#pragma omp single
  {
    local.resize(team);
    pair_force.resize(team);
    parts.resize(team);
    for (auto& b : published) b.resize(Record::kFields * threads.published_records());
  }
  local[t].resize(Record::kFields * (threads.this_thread().size() + threads.ghosts[t].size()));
  const std::vector<std::uint32_t>& exports = threads.exports[t];
  double* to = published[buffer].data() + Record::kFields * threads.export_begin[t];
  for (std::size_t e = 0; e < exports.size(); ++e) pack(p, exports[e], to + Record::kFields * e);
#pragma omp barrier
  refresh(p, threads, buffer);
}

void PackedParticles::refresh(const Particles& p, const Decomposition& threads, int buffer) {
  const std::size_t t = static_cast<std::size_t>(omp_get_thread_num());
  const ThreadShare mine = threads.this_thread();
  double* __restrict r = local[t].data();
  for (std::size_t i = mine.begin; i < mine.end; ++i) pack(p, i, r + Record::kFields * (i - mine.begin));
  refresh_ghosts(threads, buffer);
}

void PackedParticles::refresh_ghosts(const Decomposition& threads, int buffer) {
  const std::size_t t = static_cast<std::size_t>(omp_get_thread_num());
  double* __restrict r = local[t].data() + Record::kFields * threads.this_thread().size();
  const double* __restrict from = published[buffer].data();
  const std::vector<std::uint32_t>& source = threads.ghost_record[t];
  // memcpy of a fixed size, which GCC inlines as moves: std::copy_n became a
  // call of memmove per ghost, since the buffers might overlap for all it knew
  // (bench/README.md, step 23).
  for (std::size_t g = 0; g < source.size(); ++g)
    std::memcpy(r + Record::kFields * g, from + std::size_t{Record::kFields} * source[g],
                sizeof(double) * Record::kFields);
}

double* PackedParticles::pair_forces_of_mine(std::size_t slots) {
  AlignedVector<double>& mine = pair_force[static_cast<std::size_t>(omp_get_thread_num())];
  if (mine.size() < 4 * slots) mine.resize(4 * slots);
  std::fill_n(mine.data() + 4 * (slots - 1), 4, 0.0);
  return mine.data();
}

BlockParts& PackedParticles::parts_of_mine(std::size_t entries) {
  BlockParts& mine = parts[static_cast<std::size_t>(omp_get_thread_num())];
  if (mine.touching.size() < entries) {
    for (auto* a : {&mine.x, &mine.y, &mine.z, &mine.overlap, &mine.f_over_r}) a->resize(entries);
    mine.touching.resize(entries);
  }
  return mine;
}

}  // namespace jamdem
