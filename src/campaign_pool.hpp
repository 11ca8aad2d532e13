#pragma once
// `jamdem campaign run`: a campaign's unfinished runs on this machine, `jobs`
// at a time, each a child process (`jamdem campaign task`) with `threads`
// threads. Finished runs are skipped; stopped or crashed ones resume from
// their newest checkpoint. SIGINT/SIGTERM/SIGHUP are passed on to every
// running task, which checkpoints and exits; the tasks die with the pool
// however it dies (PR_SET_PDEATHSIG), so no run goes on unsupervised. One
// failing run does not stop the others.
#include <string>
#include <vector>

#include "src/campaign_dir.hpp"

namespace jamdem {

struct PoolOptions {
  int jobs = 1;
  int threads = 1;
  double progress_every_s = 10;
  std::vector<std::string> only;  // shell patterns of run names; empty: every run
};

// Exit status: 0 when every run (every run `only` names) is done, 3 when
// stopped by a signal, 1 when some run failed (each named with its error).
int run_pool(const Campaign& c, const PoolOptions& options);

}  // namespace jamdem
