#pragma once
// The driver: prepares the state, walks it through the protocol's phases
// (mix, fast compression, relax, compression at the profile's rate), hands
// each output step's sample to the series writer, and checkpoints. A resumed
// run continues from the newest intact checkpoint, bit for bit as if it had
// never stopped.
#include <filesystem>

#include "src/profile.hpp"
#include "src/state.hpp"

namespace jamdem {

struct CampaignResult {
  std::int64_t steps = 0;  // steps done in this invocation
  std::int64_t rows = 0;   // rows in the series
  double wall_seconds = 0;
  double particle_steps_per_second = 0;
  int stopped_by = 0;  // the signal that stopped it, or 0 when it finished
  std::int64_t rebuilds = 0;  // neighbour-list builds in this invocation
  double list_entries_per_particle = 0;  // at the end (full lists: both ways)
};

// Let the thread count follow a shared machine (src/thread_tuner.hpp): for
// runs whose user did not fix --threads.
struct RunOptions {
  bool adapt_threads = false;
};

CampaignResult run_campaign(const Profile& profile, const std::filesystem::path& out, bool overwrite,
                            const RunOptions& options = {});
CampaignResult resume_campaign(const std::filesystem::path& out, const RunOptions& options = {});

// Steps of the whole protocol (preparation and compression) of a profile.
std::int64_t protocol_steps(const Profile& profile);

// `steps` steps of compression at the profile's rate from a prepared state,
// with output and checkpoints as in a campaign, into `out` (for benchmarks).
CampaignResult time_compression(const Profile& profile, State st, const std::filesystem::path& out,
                                std::int64_t steps);

}  // namespace jamdem
