// The force pass's records (kernels/packed_particles.hpp): the integration
// writes its share's records itself, on every ISA path, as packing them
// from the particle arrays would; and an engine never takes those for
// current after its particles were changed between blocks.
#include <gtest/gtest.h>
#include <omp.h>

#include <cstring>
#include <string>
#include <vector>

#include "kernels/dispatch.hpp"
#include "kernels/integrate.hpp"
#include "src/prepare.hpp"
#include "tests/support.hpp"

namespace jamdem::test {
namespace {

TEST(Records, TheIntegrationWritesWhatPackingWouldOnEveryIsaPath) {
  // 401 particles: shares of every remainder by 8 and by 4 on 1 to 3 threads.
  const Profile profile = reduced_profile({"scene.particles=401", "scene.seed=3"});
  State st = prepare(profile);
  Engine engine(profile, st);
  compress_to(engine, st, 0.64, -0.02);
  const IsaPath& chosen = active_isa();
  for (const IsaPath& path : isa_paths()) {
    if (!missing_instructions(path).empty()) continue;
    use_isa(path);
    for (int team = 1; team <= 3; ++team) {
      SCOPED_TRACE(std::string(path.name) + ", " + std::to_string(team) + " threads");
      Particles p = st.particles;
      const double L = st.box_length(engine.dt());
      CellGrid grid;
      NeighbourList list;
      Decomposition threads;
      PackedParticles packed;
      std::vector<long> wrong(static_cast<std::size_t>(team), 0), checked(static_cast<std::size_t>(team), 0);
#pragma omp parallel num_threads(team)
      {
        rebuild_neighbours(p, L, 0.2, grid, list, threads, false);
        packed.resize(p, threads, 0);
        compute_contact_forces(packed, p, list, threads, engine.law(), L, engine.dt());
        integrate(p, list, threads, packed, 1, L, engine.dt(), profile.scene.material.background_viscosity);
        const ThreadShare mine = threads.this_thread();
        const std::size_t t = static_cast<std::size_t>(omp_get_thread_num());
        for (std::size_t i = mine.begin; i < mine.end; ++i) {
          double packed_now[Record::kFields];
          PackedParticles::pack(p, i, packed_now);
          wrong[t] += std::memcmp(packed_now, packed.records() + Record::kFields * (i - mine.begin),
                                  sizeof packed_now) != 0;
          ++checked[t];
        }
      }
      long all = 0;
      for (int t = 0; t < team; ++t) {
        EXPECT_EQ(wrong[static_cast<std::size_t>(t)], 0) << "thread " << t;
        all += checked[static_cast<std::size_t>(t)];
      }
      EXPECT_EQ(all, static_cast<long>(p.size()));
    }
  }
  use_isa(chosen);
}

// Velocities zeroed between two blocks (as a quasi-static leg does) must
// reach the next force pass: the records the last block's integration wrote
// hold the old ones.
TEST(Records, ABlockAfterTheParticlesWereChangedSeesTheChange) {
  const Profile profile = reduced_profile({"scene.particles=300", "scene.seed=5"});
  State st = prepare(profile);
  Engine engine(profile, st);
  compress_to(engine, st, 0.64, -0.02);
  strain_from_now(st, engine.dt(), -0.02);
  engine.run(40, false);
  Particles& p = st.particles;
  for (auto* ds : {&p.dsx, &p.dsy, &p.dsz}) std::fill(ds->begin(), ds->end(), 0.0);
  State fresh = st;  // a new engine packs everything from the particles
  Engine other(profile, fresh);
  engine.run(40, false);
  other.run(40, false);
  std::vector<std::size_t> at(p.size());  // by id: the two engines may order the particles apart
  for (std::size_t i = 0; i < p.size(); ++i) at[fresh.particles.id[i]] = i;
  long differ = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const std::size_t j = at[p.id[i]];
    differ += p.sx[i] != fresh.particles.sx[j] || p.dsx[i] != fresh.particles.dsx[j];
  }
  EXPECT_EQ(differ, 0) << "of " << p.size() << " particles";
}

}  // namespace
}  // namespace jamdem::test
