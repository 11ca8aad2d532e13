#pragma once
// `jamdem bench`: end-to-end throughput in campaign conditions. The profile's
// scene is prepared once to a jammed state (phi = 0.66 by default, reached at
// rate S or the profile's rate if faster) and cached as a checkpoint; then a
// production-like stretch of compression at the profile's rate, with series
// output and checkpoints at the profile's cadence, is timed several times.
// Its particle-steps/s are the steps', as LAMMPS's Loop time is: the run's
// setup (the engine's first list build, with its memory's first touch) and
// the checkpoint that closes the run are timed and printed beside them, and
// the rate with them too. A campaign pays them once a run (and a
// checkpoint every output.checkpoint_every_s), not once a second as a
// 2500-step stretch at N = 27000 does.
// An explicit prepared state (--state) may come from another dt: its
// velocities are carried over (ds scales with dt), so one prepared state
// serves a whole speed-accuracy scan.
//
// With --phases every pass of every step is timed on every thread (the
// neighbour builds, the force pass, the integration with its publishing, the
// barrier waits) and the driver's output and checkpoints beside them, and
// the last repetition's are printed per 1000 steps.
//
// With --campaign the prepared state is first compressed `campaign_warmup`
// steps further at the profile's own rate (cached too), so that the timed
// stretch meets what a slow campaign meets in the jammed regime: rattlers
// cooled by the background damping for 1e5 steps and more, contacts relaxed
// at the campaign's rate rather than the preparation's.
#include <filesystem>

#include "src/profile.hpp"
#include "src/state.hpp"

namespace jamdem {

struct BenchOptions {
  double phi = 0.66;
  std::int64_t steps = 20000;
  int repeat = 3;
  std::filesystem::path state;  // prepared state; default: a cache file per scene
  std::filesystem::path keep;   // keep the last repetition's run directory here
  bool campaign = false;        // time the campaign's own start instead (see above)
  std::int64_t campaign_warmup = 100000;
  bool phases = false;  // print the time of each pass, a thread each (Engine::time_passes)
};

// The profile's scene prepared to `phi` (cached, or in `state` if given),
// velocities scaled to the profile's dt, ready for a new phase.
State prepared_state(const Profile& profile, double phi, const std::filesystem::path& state = {});

// The prepared state at `phi`, then `warmup` steps at the profile's rate
// (cached, or in `state`), as for prepared_state.
State campaign_state(const Profile& profile, double phi, std::int64_t warmup, const std::filesystem::path& state = {});

// Prints the results; returns the median particle-steps per second.
double run_bench(const Profile& profile, const BenchOptions& options);

}  // namespace jamdem
