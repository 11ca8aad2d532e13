// Compiled once per ISA path (CMakeLists.txt, jamdem_isa_kernels), into the
// namespace JAMDEM_ISA_NS names; kernels/dispatch.cpp calls the one the CPU
// runs best. The force kernel is the one for the ISA it is compiled for.
#include "kernels/contact_forces.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>

#if defined(__AVX512F__)
#include "kernels/block_forces_avx512.hpp"
#elif defined(__AVX2__)
#include "kernels/block_forces_avx2.hpp"
#else
#include "kernels/block_forces_portable.hpp"
#endif
#include "kernels/isa_kernels.hpp"
#include "kernels/near_masks.hpp"

namespace jamdem::JAMDEM_ISA_NS {

namespace {

// An output step's force pass: the forces and the sums over each particle's
// contacts, in its list order, block by block of the build's rows, whose row
// r of a lane is entry r of its particle's list: the pair law's parts from
// the path's vector kernel, then summed as pair_contact's (the same bits as
// that loop over p's particles, which took 2.5 ms a row on one thread of two
// at N = 27000: bench/README.md, step 25). The forces are the force pass's
// bits: the entries the rows in use leave out, and those that do not touch,
// add exact zeros there.
void measure_contacts(const double* records, PackedParticles& packed, const NeighbourList& list, ThreadShare mine,
                      const ForceConstants& constants, ContactMeasurements* m, Particles& p) {
  for (std::size_t b = mine.first_unit(kLanes); b < mine.last_unit(kLanes); ++b) {
    const std::uint32_t begin = list.block_offset[b];
    BlockParts& parts = packed.parts_of_mine(list.block_offset[b + 1] - begin);
    block_parts(records, list, b, mine.begin, constants, parts);
    for (std::uint32_t l = 0; l < kLanes; ++l) {
      const std::uint32_t i = list.built_lane_particle[b * kLanes + l];
      if (i == NeighbourList::kNoParticle) continue;
      double f[3] = {0, 0, 0}, w[6] = {0, 0, 0, 0, 0, 0};
      double energy = 0, overlap_sum = 0, overlap_max = 0;
      std::uint32_t contacts = 0;
      for (std::uint32_t r = 0; r < list.offset[i + 1] - list.offset[i]; ++r) {
        const std::size_t at = std::size_t{r} * kLanes + l;
        m->in_contact[list.offset[i] + r] = parts.touching[at];
        if (!parts.touching[at]) continue;
        const double x = parts.x[at], y = parts.y[at], z = parts.z[at], overlap = parts.overlap[at];
        f[0] += parts.f_over_r[at] * x;
        f[1] += parts.f_over_r[at] * y;
        f[2] += parts.f_over_r[at] * z;
        const double h = 0.5 * parts.f_over_r[at];
        w[0] += h * x * x;
        w[1] += h * y * y;
        w[2] += h * z * z;
        w[3] += h * x * y;
        w[4] += h * x * z;
        w[5] += h * y * z;
        energy += 0.25 * constants.k * overlap * overlap;
        overlap_sum += overlap;
        overlap_max = std::max(overlap_max, overlap);
        ++contacts;
      }
      p.fx[i] = f[0], p.fy[i] = f[1], p.fz[i] = f[2];
      for (int c = 0; c < 6; ++c) m->virial[c][i] = w[c];
      m->energy[i] = energy;
      m->overlap_sum[i] = overlap_sum;
      m->overlap_max[i] = overlap_max;
      m->contacts[i] = contacts;
    }
  }
}

}  // namespace

void compute_contact_forces(PackedParticles& packed, Particles& p, const NeighbourList& list,
                            const Decomposition& threads, const ContactLaw& law, double L, double dt,
                            ContactMeasurements* measure, ForcePass pass) {
  if (threads.team != omp_get_num_threads()) {
    std::fprintf(stderr, "jamdem: internal error: a neighbour list built by %d threads used by %d\n", threads.team,
                 omp_get_num_threads());
    std::abort();
  }
  // v_scale: reduced displacement per step -> velocity
  const ForceConstants constants{L, L / dt, law.stiffness, law.viscosity};
  // Each thread the blocks of its own particles (whole windows, so whole
  // blocks), from its own records. Which thread computes a block changes
  // no bit of it.
  const ThreadShare mine = threads.this_thread();
  const double* records = packed.records();
  const std::size_t first = mine.first_unit(kLanes), last = mine.last_unit(kLanes);
  if (measure) {
    measure_contacts(records, packed, list, mine, constants, measure, p);
  } else if (pass.pairs && list.pairs) {
    // The thread's own pair forces: it reads only those it wrote
    // (neighbours.hpp), so it needs no other thread to have got as far.
    double* pair_force = packed.pair_forces_of_mine(list.half_entries(mine) + std::size_t{1});  // the last stays zero
    // Window by window, the pairs, then their sums: a particle's pairs lie
    // in its own half list or in those of the particles of its share before
    // it (neighbours.hpp), mostly in the windows just before, still in cache.
    const std::uint32_t first_slot = list.half_block_offset[first];  // the entry of slot 0
    const std::uint32_t prefetch_until = pass.prefetch && last > first ? list.half_row_end[last - 1] : 0;
    constexpr std::size_t kBlocks = NeighbourList::kWindow / kLanes;  // a window's
    for (std::size_t w = first; w < last; w += kBlocks) {
      const std::size_t w_end = std::min(last, w + kBlocks);
      for (std::size_t b = w; b < w_end; ++b)
        pair_block_forces(records, list, b, mine.begin, constants, prefetch_until, pair_force, first_slot);
      for (std::size_t b = w; b < w_end; ++b) sum_pair_forces(list, b, pair_force, p);
    }
  } else {
    const std::uint32_t prefetch_until = pass.prefetch ? list.block_offset[last] : 0;
    for (std::size_t b = first; b < last; ++b) block_forces(records, list, b, mine.begin, constants, prefetch_until, p);
  }
}

void near_rows_of_block(const double* records, const NeighbourList& list, std::size_t b, std::size_t share_begin,
                        double L, double near_skin, std::uint8_t* near) {
  near_masks(records, list, b, share_begin, L, near_skin, near);
}

}  // namespace jamdem::JAMDEM_ISA_NS
