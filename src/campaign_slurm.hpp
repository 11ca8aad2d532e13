#pragma once
// `jamdem campaign slurm`: a SLURM job array for a campaign, one array task
// per run (DIR/slurm/array.sh). Each task runs or resumes its run; SLURM
// signals it `margin_s` seconds before the wall-time limit, the run
// checkpoints, and the task requeues itself while its run is unfinished, so
// a campaign longer than any time slot chains through as many as it needs.
#include <map>
#include <string>

#include "src/campaign_dir.hpp"

namespace jamdem {

struct SlurmOptions {
  std::string time;  // --time of one array task: [D-]HH:MM:SS
  std::string partition, account;
  std::string binary;  // the jamdem the nodes run; default: this one
  int margin_s = 0;    // seconds before the limit to checkpoint; 0: derived from the time
  bool submit = false;
};

// Check the options (and, for submit, that sbatch is there) before anything
// is written; throws CampaignError naming the problem.
void check_slurm_options(const SlurmOptions& o);

// Write DIR/slurm/array.sh; with `submit`, submit it and record the job id in
// DIR/slurm/jobs.txt. Returns what to tell the user.
std::string write_slurm_array(const Campaign& c, const SlurmOptions& o);

// What SLURM says of the campaign's newest array (DIR/slurm/jobs.txt), by
// run index: "PENDING (BeginTime)", "RUNNING", ... and its restart count.
// Empty where no array was submitted or squeue is not on PATH.
struct SlurmTaskState {
  std::string state;
  std::int64_t restarts = 0;
};
std::map<std::size_t, SlurmTaskState> query_slurm(const Campaign& c);

}  // namespace jamdem
