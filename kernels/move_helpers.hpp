#pragma once
// What every pass that moves particles does, shared by the Verlet
// integration (compiled once per ISA path) and the FIRE minimiser
// (baseline): wrap positions into the box, measure the displacement since
// the list build, publish the exports' records.
// In an anonymous namespace on purpose: each object file gets its own copy
// with internal linkage, so an AVX-512 copy can never be the one the linker
// keeps for baseline code (kernels/isa_kernels.hpp, tests/check_isa_symbols).
#include <cstdint>
#include <vector>

#include "kernels/neighbours.hpp"
#include "kernels/packed_particles.hpp"

namespace jamdem {
namespace {

// Wrap a reduced coordinate back into [0, 1), counting the image crossed.
// s - 1 is exact for s in [1, 2) (Sterbenz); s + 1 for s in [-1, 0) rounds
// by 2^-54 at most, and for s in [-2^-54, 0) it rounds to 1: then s stays
// in its image as 0 (off by |s|; counting the crossing as well would put it
// off by a box length). Written as selects, not branches, so that the
// integration loop vectorises.
inline void wrap(double& s, std::int32_t& image) {
  const bool above = s >= 1.0, below = s < 0.0;
  double w = above ? s - 1.0 : below ? s + 1.0 : s;
  const bool rounded = w >= 1.0;
  w = rounded ? 0.0 : w;
  image += static_cast<std::int32_t>(above) - static_cast<std::int32_t>(below && !rounded);
  s = w;
}

// Squared reduced displacement from (x0, y0, z0), where the list was built,
// to (x, y, z): plain values, so that the integration's loop still vectorises.
inline double moved2_since_build(double x, double y, double z, double x0, double y0, double z0) {
  const double dx = minimum_image(x - x0), dy = minimum_image(y - y0), dz = minimum_image(z - z0);
  return dx * dx + dy * dy + dz * dz;
}

// The calling thread's exports' new records into `packed`'s buffer `buffer`,
// for the other threads' next force pass.
inline void publish_exports(const Particles& p, const Decomposition& threads, PackedParticles& packed, int buffer) {
  const std::size_t t = static_cast<std::size_t>(omp_get_thread_num());
  const std::vector<std::uint32_t>& exports = threads.exports[t];
  double* published = packed.published[buffer].data() + Record::kFields * threads.export_begin[t];
  for (std::size_t e = 0; e < exports.size(); ++e) PackedParticles::publish(p, exports[e], published + Record::kFields * e);
  PackedParticles::publish_done();
}

}  // namespace
}  // namespace jamdem
