#pragma once
// The driver: advances a State through the rest of its protocol's phases
// (src/phase_plan.hpp), a block of steps at a time, and around the steps
// schedules the output: series rows at every output_every_phi of the
// compression, event detection and the snapshots around events, flushes,
// checkpoints (by wall time, by steps, on a stop signal, at the end),
// blow-up checks, the thread count on a shared machine, the progress line
// and RUN/status.toml.
#include <cstdint>
#include <memory>

#include "src/engine.hpp"
#include "src/phase_plan.hpp"
#include "src/profile.hpp"
#include "src/state.hpp"

namespace jamdem {

class RunDirectory;
class SeriesWriter;

struct RunResult {
  std::int64_t steps = 0;  // steps done in this invocation
  std::int64_t rows = 0;   // rows in the series
  double wall_seconds = 0;
  double particle_steps_per_second = 0;
  int stopped_by = 0;  // the signal that stopped it, or 0 when it finished
  std::int64_t rebuilds = 0;  // neighbour-list builds in this invocation
  std::int64_t near_filters = 0;  // and near rows filtered from them (kernels/neighbours.hpp, keep_near)
  double list_entries_per_particle = 0;  // at the end (full lists: both ways)
  double rows_per_particle = 0;  // the entries the force pass runs over at the end, padding included
  double skin = 0, built_skin = 0;  // the rows' in use and the last build's, in <d> (src/skin_rule.hpp)
  int prefetching_threads = 0;  // whose last trial kept prefetching (src/force_pass_choice.hpp)
  int pair_force_threads = 0;   // and pair forces
  // With RunOptions::time_passes: the engine's passes, a thread each, and
  // the driver's own output (rows, events, snapshots, flushes) and checkpoints.
  std::vector<PassSeconds> passes;
  double output_seconds = 0, checkpoint_seconds = 0;
  // Of wall_seconds: the engine's first list build (Engine::setup_seconds;
  // 0 when the run took none) and the checkpoint that closes the run.
  double setup_seconds = 0, closing_checkpoint_seconds = 0;
};

// Let the thread count follow a shared machine (src/thread_tuner.hpp): for
// runs whose user did not fix --threads.
struct RunOptions {
  bool adapt_threads = false;
  bool time_passes = false;  // time every pass of every step (jamdem bench --phases)
};

class Driver {
 public:
  Driver(const Profile& profile, RunDirectory& run, State& st, SeriesWriter& series, const RunOptions& options = {});
  ~Driver();
  void enter(Phase phase);  // start the phase at the current step
  void enter(const PhasePlan& ph);
  // A branch's new compression, already set up in the State: a quasi-static
  // one starts its first strain step and minimisation here.
  void begin_branch_compression();
  void checkpoint();
  RunResult run();  // to the end of the protocol, or until a stop signal

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace jamdem
