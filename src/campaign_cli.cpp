#include "src/campaign_cli.hpp"

#include <unistd.h>

#include <filesystem>
#include <iostream>

#include "src/campaign_status.hpp"
#include "src/campaign_task.hpp"
#include "src/ensemble.hpp"

namespace jamdem {

namespace fs = std::filesystem;

CampaignCommands::CampaignCommands(CLI::App& app) {
  campaign_ = app.add_subcommand("campaign", "plans of many runs: run, status, slurm, analyze");
  campaign_->require_subcommand(1);

  run_ = campaign_->add_subcommand("run", "run a plan's runs on this machine; run it again to continue");
  run_->add_option("plan", plan_, "plan (TOML)")->required();
  run_->add_option("--out", dir_, "campaign directory; default runs/<plan name>-campaign");
  run_->add_option("--jobs", jobs_, "runs at a time (default: cores / threads)")->check(CLI::PositiveNumber);
  run_->add_option("--threads", threads_, "threads per run (default: the plan's, else 1)")->check(CLI::PositiveNumber);
  run_->add_option("--progress", pool_.progress_every_s, "seconds between progress lines (default 10)")
      ->check(CLI::PositiveNumber);
  run_->add_flag("--add", add_, "add the plan's new runs to an existing campaign");
  run_->add_option("--only", pool_.only, "run only the runs whose names match these shell patterns, e.g. 'rate-XXXS_seed-[12]'")
      ->take_all();

  status_ = campaign_->add_subcommand("status", "every run's state, progress and ETA");
  status_->add_option("dir", dir_, "campaign directory")->required();
  status_->add_flag("--json", json_, "as JSON");
  status_->add_flag("--toml", toml_, "as TOML");

  slurm_ = campaign_->add_subcommand("slurm", "write (and submit) a SLURM job array for a plan");
  slurm_->add_option("plan", plan_, "plan (TOML)")->required();
  slurm_->add_option("--out", dir_, "campaign directory, on a file system the nodes share")->required();
  slurm_->add_option("--time", slurm_options_.time, "wall-time limit of one array task, [D-]HH:MM:SS")->required();
  slurm_->add_option("--partition", slurm_options_.partition, "SLURM partition");
  slurm_->add_option("--account", slurm_options_.account, "SLURM account");
  slurm_->add_option("--threads", threads_, "threads (--cpus-per-task) per run (default: the plan's, else 1)")
      ->check(CLI::PositiveNumber);
  slurm_->add_option("--signal-margin", slurm_options_.margin_s,
                     "seconds before the limit at which a task checkpoints and requeues")
      ->check(CLI::PositiveNumber);
  slurm_->add_option("--binary", slurm_options_.binary, "the jamdem the nodes run (default: this one)");
  slurm_->add_flag("--submit", slurm_options_.submit, "submit the array with sbatch");
  slurm_->add_flag("--add", add_, "add the plan's new runs to an existing campaign");

  analyze_ = campaign_->add_subcommand("analyze", "ensemble statistics over seeds -> DIR/ensemble.toml");
  analyze_->add_option("dir", dir_, "campaign directory")->required();

  task_ = campaign_->add_subcommand("task", "run or resume one run of a campaign (what the pool and SLURM run)");
  task_->add_option("dir", dir_, "campaign directory")->required();
  task_->add_option("--run", task_run_, "the run's name");
  task_->add_option("--index", task_index_, "the run's index (SLURM_ARRAY_TASK_ID)");

  keys_ = campaign_->add_subcommand("keys", "print the plan keys as a Markdown table");
}

int CampaignCommands::run() {
  if (*keys_) {
    std::cout << plan_reference();
    return 0;
  }
  if (*status_) {
    const Campaign c = read_campaign(dir_);
    const CampaignReport report = survey(c);
    std::cout << (json_ || toml_ ? status_toml(c, report, json_) : status_table(c, report));
    return 0;
  }
  if (*analyze_) {
    std::cout << analyze_campaign(read_campaign(dir_));
    return 0;
  }
  if (*task_) {
    const Campaign c = read_campaign(dir_);
    if (task_run_.empty() == (task_index_ < 0))
      throw CampaignError("campaign task: give the run as --run NAME or --index I (one of them)");
    if (task_index_ >= static_cast<int>(c.runs.size()))
      throw CampaignError("campaign task: --index " + std::to_string(task_index_) + " is beyond the campaign's " +
                          std::to_string(c.runs.size()) + " runs");
    return run_task(c, task_run_.empty() ? c.runs[static_cast<std::size_t>(task_index_)] : c.find(task_run_));
  }
  // run and slurm: expand and check the plan before anything is written.
  const Plan plan = load_plan(plan_);
  if (*slurm_) check_slurm_options(slurm_options_);
  // Not runs/<name>: that is where `jamdem run` puts the profile of that name.
  if (dir_.empty()) dir_ = (fs::path("runs") / (fs::path(plan_).stem().string() + "-campaign")).string();
  Campaign c = open_campaign(plan, dir_, add_);
  if (threads_ > 0) c.threads = threads_;
  if (*slurm_) {
    std::cout << write_slurm_array(c, slurm_options_);
    return 0;
  }
  pool_.threads = c.threads;
  const long cores = ::sysconf(_SC_NPROCESSORS_ONLN);
  pool_.jobs = jobs_ > 0 ? jobs_ : std::max(1, static_cast<int>(cores) / pool_.threads);
  return run_pool(c, pool_);
}

}  // namespace jamdem
