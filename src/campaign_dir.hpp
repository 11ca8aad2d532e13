#pragma once
// A campaign directory: a plan expanded once into its runs, and where each
// run stands. Self-contained, so that `campaign status`, a SLURM task or a
// later `campaign run` needs nothing but the directory:
//
//   DIR/campaign.toml         the runs: name, index, axis values (written last)
//   DIR/plan.toml             the plan as it was first given
//   DIR/profiles/<name>.toml  each run's resolved profile
//   DIR/runs/<name>/          each run's ordinary run directory (jamdem run)
//   DIR/logs/<name>.log       what each run's task printed, every attempt
//   DIR/tasks/<name>.toml     each run's task record: attempts, requeues, outcome, last error
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "src/plan.hpp"
#include "src/status.hpp"

namespace jamdem {

struct CampaignError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct CampaignRun {
  std::string name;
  std::vector<std::pair<std::string, std::string>> axes;  // (profile key, value as TOML text)
  std::string profile;                                    // resolved
};

struct Campaign {
  std::filesystem::path dir;
  std::string plan;  // the plan file it came from
  int threads = 1;   // per run
  std::vector<CampaignRun> runs;

  std::filesystem::path run_dir(const CampaignRun& r) const { return dir / "runs" / r.name; }
  std::filesystem::path log_file(const CampaignRun& r) const { return dir / "logs" / (r.name + ".log"); }
  std::filesystem::path task_file(const CampaignRun& r) const { return dir / "tasks" / (r.name + ".toml"); }
  const CampaignRun& find(const std::string& name) const;
};

// Create DIR from the plan, or, where DIR holds a campaign already, check
// that it is this plan's: a run that would change or vanish is refused,
// naming it and the keys that differ, and new runs are refused unless `add`
// (then appended). Nothing is written unless every check passes.
Campaign open_campaign(const Plan& plan, const std::filesystem::path& dir, bool add);

// The campaign in DIR (throws CampaignError when there is none).
Campaign read_campaign(const std::filesystem::path& dir);

// What a run's task last did (DIR/tasks/<name>.toml).
struct TaskRecord {
  std::int64_t attempts = 0;
  std::int64_t requeues = 0;  // SLURM_RESTART_COUNT of the newest attempt
  std::string outcome;        // "running", "done", "stopped" or "failed"
  std::string error;          // of the last failure
  std::string host, slurm_job, isa;
  std::int64_t pid = 0;
  std::int64_t started = 0, ended = 0;  // unix time of the newest attempt
};
TaskRecord read_task(const Campaign& c, const CampaignRun& r);
void write_task(const Campaign& c, const CampaignRun& r, const TaskRecord& t);

enum class RunState { Queued, Running, Stopped, Failed, Done };
const char* state_name(RunState s);

struct RunView {
  RunState state = RunState::Queued;
  std::optional<RunStatus> status;  // the run's own status.toml
  TaskRecord task;
  std::int64_t total_steps = 0;  // of the whole protocol, from the profile
  std::int64_t particles = 0;
  std::string scheduler;  // what SLURM says of the run's array task, if anything
};
RunView look_at(const Campaign& c, const CampaignRun& r);

}  // namespace jamdem
