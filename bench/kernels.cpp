// Kernel benchmarks at N = 1000, 3375, 27000, 85184 in a jammed state
// (phi = 0.66), on 1 and 2 threads. Counters: particles per second (for the
// per-step kernels: particle-steps per second).
//
// States are prepared once and cached in $TMPDIR/jamdem-bench/: N = 1000,
// 1331 and 3375 as `jamdem bench` prepares them (the demo protocol, then
// rate S to phi = 0.66); 27000 and 85184 are the 1000 and 1331 states tiled
// 3x3x3 and 4x4x4 (periodic copies: the local structure the kernels see is
// that of the same jammed packing).
#include <benchmark/benchmark.h>
#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>

#include "kernels/contact_forces.hpp"
#include "kernels/integrate.hpp"
#include "src/bench.hpp"
#include "src/checkpoint.hpp"
#include "src/engine.hpp"
#include "src/observables.hpp"
#include "src/prepare.hpp"

namespace jamdem {
namespace {

namespace fs = std::filesystem;

// The demo's scene (rate XS) at N particles.
Profile bench_profile(std::int64_t n) {
  return load_profile(JAMDEM_SOURCE_DIR "/profiles/demo.toml", {"scene.particles=" + std::to_string(n)});
}

// Periodic copies of a state, k per axis.
State tiled(const State& base, int k) {
  const Particles& b = base.particles;
  State st = base;
  Particles& p = st.particles;
  const std::size_t n = b.size();
  p.resize(n * k * k * k);
  std::size_t i = 0;
  for (int z = 0; z < k; ++z)
    for (int y = 0; y < k; ++y)
      for (int x = 0; x < k; ++x)
        for (std::size_t j = 0; j < n; ++j, ++i) {
          p.sx[i] = (b.sx[j] + x) / k, p.sy[i] = (b.sy[j] + y) / k, p.sz[i] = (b.sz[j] + z) / k;
          p.dsx[i] = b.dsx[j] / k, p.dsy[i] = b.dsy[j] / k, p.dsz[i] = b.dsz[j] / k;
          p.diameter[i] = b.diameter[j];
          p.inv_mass[i] = b.inv_mass[j];
        }
  st.phase_start_box = base.box_length(bench_profile(n).dt()) * k;
  st.phase_start_step = st.step;
  return st;
}

const State& jammed(std::int64_t n) {
  static std::map<std::int64_t, State> states;
  if (auto it = states.find(n); it != states.end()) return it->second;
  const fs::path cache = fs::temp_directory_path() / "jamdem-bench" / ("kernel-state-" + std::to_string(n) + ".h5");
  const Profile profile = bench_profile(n);
  if (fs::exists(cache)) {
    try {
      return states[n] = read_checkpoint(cache, profile.resolved);
    } catch (const CheckpointError&) {
      fs::remove(cache);  // from an older jamdem: prepare again
    }
  }
  fs::create_directories(cache.parent_path());
  State st = n == 27000   ? tiled(jammed(1000), 3)
             : n == 85184 ? tiled(jammed(1331), 4)
                          : prepared_state(profile, 0.66);
  const fs::path written = write_checkpoint(cache.parent_path(), st, profile.resolved, 1000);
  fs::rename(written, cache);
  return states[n] = read_checkpoint(cache, profile.resolved);
}

// A ready engine on a copy of the jammed state, lists built.
struct Setup {
  Profile profile;
  State st;
  Engine engine;
  explicit Setup(std::int64_t n) : profile(bench_profile(n)), st(jammed(n)), engine(profile, st) { engine.run(1, false); }
};

// For the kernels called on their own: the particles listed and packed for
// a team of `threads`, as the engine does for that team. With a build
// thicker than the profile's skin (`thick`, in mean diameters): near rows
// of the profile's skin filtered from it, as where lists are used up fast.
struct Listed {
  CellGrid grid;
  NeighbourList list;
  Decomposition shares;
  PackedParticles packed;
  Listed(Setup& s, int threads, double thick = 0, bool half_lists = true) {
    const double L = s.st.box_length(s.engine.dt()), d = s.profile.scene.mean_diameter;
    const double skin = s.profile.numerics.skin * d;
#pragma omp parallel num_threads(threads)
    {
      rebuild_neighbours(s.st.particles, L, std::max(skin, thick * d), grid, list, shares, half_lists);
      packed.resize(s.st.particles, shares, 0);
      if (thick * d > skin) keep_near(packed, s.st.particles, L, skin, list, shares);
    }
  }
};

void per_particle(benchmark::State& state, std::size_t n) {
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * n));
  state.counters["particle-steps/s"] =
      benchmark::Counter(static_cast<double>(state.iterations() * n), benchmark::Counter::kIsRate);
}

void BM_CellsAndMortonOrder(benchmark::State& state) {
  Setup s(state.range(0));
  omp_set_num_threads(static_cast<int>(state.range(1)));
  CellGrid grid;
  for (auto _ : state) {
    const double L = s.st.box_length(s.engine.dt());
    grid.resize(CellGrid::cells_per_axis(L, 8.0 / 3 + 0.2));
    grid.order = morton_order(s.st.particles, grid);  // as a build's first phase, on one thread
    grid.reordered.resize(s.st.particles.size());
    s.st.particles.reorder_into(grid.order, grid.reordered, 0, s.st.particles.size());
    s.st.particles.swap(grid.reordered);
    fill_cell_starts(s.st.particles, grid);
  }
  per_particle(state, s.st.particles.size());
}

// Full lists, and with half_lists also the pair-force kernels' half lists
// and pair slots (where the ISA path has them).
void neighbour_list_build(benchmark::State& state, bool half_lists) {
  Setup s(state.range(0));
  CellGrid grid;
  NeighbourList list;
  Decomposition shares;
  const double L = s.st.box_length(s.engine.dt());
  const int threads = static_cast<int>(state.range(1));
  for (auto _ : state) {
#pragma omp parallel num_threads(threads)
    rebuild_neighbours(s.st.particles, L, 0.1 * s.profile.scene.mean_diameter, grid, list, shares, half_lists);
  }
  per_particle(state, s.st.particles.size());
  const double n = static_cast<double>(s.st.particles.size());
  state.counters["entries/particle"] = static_cast<double>(list.entries()) / n;
  state.counters["padded/particle"] = static_cast<double>(list.sliced.size()) / n;  // sliced-ELL, with padding
}
void BM_NeighbourListBuild(benchmark::State& state) { neighbour_list_build(state, false); }
void BM_NeighbourListBuildHalfLists(benchmark::State& state) { neighbour_list_build(state, true); }

// The force pass, without and with prefetching the rows ahead, and with
// pair forces where the path has them (the engine measures which pays,
// src/force_pass_choice.hpp).
void contact_forces(benchmark::State& state, ForcePass pass, double thick = 0) {
  Setup s(state.range(0));
  const double L = s.st.box_length(s.engine.dt());
  const int threads = static_cast<int>(state.range(1));
  Listed l(s, threads, thick);
  for (auto _ : state) {
#pragma omp parallel num_threads(threads)
    {
      l.packed.refresh_ghosts(l.shares, 0);  // as at an engine's step: the share's records the integration's
      compute_contact_forces(l.packed, s.st.particles, l.list, l.shares, s.engine.law(), L, s.engine.dt(),
                             nullptr, pass);
    }
  }
  per_particle(state, s.st.particles.size());
  // Rows of 8 lanes the pass runs over (with the CPU's clock: cycles a
  // row), the pair kernel's where it computes pair forces.
  const auto& begin = pass.pairs ? l.list.half_row_begin : l.list.block_offset;
  const auto& end = pass.pairs ? l.list.half_row_end : l.list.row_end;
  std::size_t rows = 0;
  for (std::size_t b = 0; b + 1 < begin.size(); ++b) rows += (end[b] - begin[b]) / NeighbourList::kLanes;
  state.counters["rows/particle"] = static_cast<double>(rows) / static_cast<double>(s.st.particles.size());
}
void BM_ContactForces(benchmark::State& state) { contact_forces(state, {}); }
void BM_ContactForcesPrefetching(benchmark::State& state) { contact_forces(state, {.prefetch = true}); }
void BM_ContactForcesPairs(benchmark::State& state) { contact_forces(state, {.pairs = true}); }
void BM_ContactForcesPairsPrefetching(benchmark::State& state) {
  contact_forces(state, {.prefetch = true, .pairs = true});
}
// Near rows of the profile's skin from a build of 0.4 diameters.
void BM_ContactForcesNearRows(benchmark::State& state) { contact_forces(state, {}, 0.4); }
void BM_ContactForcesNearRowsPairs(benchmark::State& state) { contact_forces(state, {.pairs = true}, 0.4); }

// A filter of near rows (the profile's skin) from a build of 0.4
// diameters, with and without what pair forces need.
void near_row_filter(benchmark::State& state, bool pairs) {
  Setup s(state.range(0));
  const double L = s.st.box_length(s.engine.dt());
  const int threads = static_cast<int>(state.range(1));
  Listed l(s, threads, 0.4, pairs);
  const double skin = s.profile.numerics.skin * s.profile.scene.mean_diameter;
  for (auto _ : state) {
#pragma omp parallel num_threads(threads)
    keep_near(l.packed, s.st.particles, L, skin, l.list, l.shares);
  }
  per_particle(state, s.st.particles.size());
}
void BM_NearRowFilter(benchmark::State& state) { near_row_filter(state, false); }
void BM_NearRowFilterPairs(benchmark::State& state) { near_row_filter(state, true); }

void BM_Integrate(benchmark::State& state) {
  Setup s(state.range(0));
  const double L = s.st.box_length(s.engine.dt());
  const int threads = static_cast<int>(state.range(1));
  Listed l(s, threads);
  for (auto _ : state) {
#pragma omp parallel num_threads(threads)
    integrate(s.st.particles, l.list, l.shares, l.packed, 1, L, s.engine.dt(),
              s.profile.scene.material.background_viscosity);
  }
  per_particle(state, s.st.particles.size());
}

// Rattlers long cooled by the background damping: no contacts, and reduced
// displacements deep in the subnormal range, where a campaign's rattlers
// would linger without the integration's flush (kernels/integrate.cpp;
// issue 15). Without it every pass here works on subnormals; with it the
// first pass sets them to 0.
void BM_IntegrateSubnormalRattlers(benchmark::State& state) {
  Setup s(state.range(0));
  const double L = s.st.box_length(s.engine.dt());
  const int threads = static_cast<int>(state.range(1));
  Listed l(s, threads);
  Particles& p = s.st.particles;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double tiny = (i % 2 ? 1e-310 : -1e-310) * static_cast<double>(1 + i % 16);
    p.dsx[i] = tiny, p.dsy[i] = -tiny, p.dsz[i] = 0.5 * tiny;
    p.fx[i] = p.fy[i] = p.fz[i] = 0;
  }
  for (auto _ : state) {
#pragma omp parallel num_threads(threads)
    integrate(p, l.list, l.shares, l.packed, 1, L, s.engine.dt(), s.profile.scene.material.background_viscosity);
  }
  per_particle(state, p.size());
}

// The full step as the engine runs it (one parallel region per 100 steps).
void BM_Step(benchmark::State& state) {
  Setup s(state.range(0));
  omp_set_num_threads(static_cast<int>(state.range(1)));
  for (auto _ : state) s.engine.run(100, false);
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * 100 * s.st.particles.size()));
  state.counters["particle-steps/s"] = benchmark::Counter(
      static_cast<double>(state.iterations() * 100 * s.st.particles.size()), benchmark::Counter::kIsRate);
}

// An output step's extra work: the measuring force pass and the observables.
void BM_Observables(benchmark::State& state) {
  Setup s(state.range(0));
  omp_set_num_threads(static_cast<int>(state.range(1)));
  SeriesMemory memory;
  for (auto _ : state) {
    s.engine.run(1, true);
    benchmark::DoNotOptimize(observe(s.profile, s.engine, memory));
  }
  per_particle(state, s.st.particles.size());
}

// Writing one checkpoint (synced to disk) of the state, in $TMPDIR.
void BM_Checkpoint(benchmark::State& state) {
  Setup s(state.range(0));
  const fs::path dir = fs::temp_directory_path() / ("jamdem-bench-checkpoint-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::uintmax_t bytes = 0;
  for (auto _ : state) {
    const fs::path written = write_checkpoint(dir, s.st, s.profile.resolved);
    bytes = fs::file_size(written);
    ++s.st.step;  // a new file name each time; the newest two are kept
  }
  fs::remove_all(dir);
  state.counters["bytes"] = static_cast<double>(bytes);
}

void sizes(benchmark::internal::Benchmark* b) {
  for (std::int64_t n : {1000, 3375, 27000, 85184})
    for (std::int64_t threads : {1, 2}) b->Args({n, threads});
  b->ArgNames({"N", "threads"})->UseRealTime()->Unit(benchmark::kMicrosecond);
}

BENCHMARK(BM_CellsAndMortonOrder)->Apply(sizes);
BENCHMARK(BM_NeighbourListBuild)->Apply(sizes);
BENCHMARK(BM_NeighbourListBuildHalfLists)->Apply(sizes);
BENCHMARK(BM_ContactForces)->Apply(sizes);
BENCHMARK(BM_ContactForcesPrefetching)->Apply(sizes);
BENCHMARK(BM_ContactForcesPairs)->Apply(sizes);
BENCHMARK(BM_ContactForcesPairsPrefetching)->Apply(sizes);
BENCHMARK(BM_ContactForcesNearRows)->Apply(sizes);
BENCHMARK(BM_ContactForcesNearRowsPairs)->Apply(sizes);
BENCHMARK(BM_NearRowFilter)->Apply(sizes);
BENCHMARK(BM_NearRowFilterPairs)->Apply(sizes);
BENCHMARK(BM_Integrate)->Apply(sizes);
BENCHMARK(BM_IntegrateSubnormalRattlers)->Apply(sizes);
BENCHMARK(BM_Step)->Apply(sizes);
BENCHMARK(BM_Observables)->Apply(sizes);
BENCHMARK(BM_Checkpoint)->ArgsProduct({{1000, 3375, 27000, 85184}, {1}})->ArgNames({"N", "threads"})
    ->UseRealTime()->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace jamdem

BENCHMARK_MAIN();
