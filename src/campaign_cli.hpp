#pragma once
// The `jamdem campaign ...` subcommands: run, status, slurm, analyze, keys,
// and task (what the pool and a SLURM array task run).
#include <CLI/CLI.hpp>
#include <string>

#include "src/campaign_pool.hpp"
#include "src/campaign_slurm.hpp"

namespace jamdem {

class CampaignCommands {
 public:
  explicit CampaignCommands(CLI::App& app);
  bool chosen() const { return campaign_->parsed(); }
  int run();  // the exit status

 private:
  CLI::App *campaign_, *run_, *status_, *slurm_, *analyze_, *task_, *keys_;
  std::string plan_, dir_, task_run_;
  int threads_ = 0, jobs_ = 0, task_index_ = -1;
  bool add_ = false, json_ = false, toml_ = false;
  PoolOptions pool_;
  SlurmOptions slurm_options_;
};

}  // namespace jamdem
