#pragma once
// One run of a campaign, run or resumed in this process: the unit of work of
// the local pool (src/campaign_pool.hpp) and of a SLURM array task
// (src/campaign_slurm.hpp). A run with a checkpoint resumes from it, bit for
// bit (`jamdem resume`); one without starts afresh (`jamdem run`). The task
// record (DIR/tasks/<name>.toml) says what happened.
#include "src/campaign_dir.hpp"

namespace jamdem {

// Exit statuses of `jamdem campaign task`.
enum TaskExit : int {
  kTaskDone = 0,
  kTaskFailed = 2,   // the error is in the task record and the log
  kTaskStopped = 3,  // stopped by a signal, with a checkpoint: run it again to continue
  kTaskBusy = 4,     // another process holds the run's lock; nothing was touched
};

int run_task(const Campaign& c, const CampaignRun& r);

}  // namespace jamdem
