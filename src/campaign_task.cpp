#include "src/campaign_task.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <iostream>

#include "src/analysis.hpp"
#include "kernels/dispatch.hpp"
#include "src/checkpoint.hpp"
#include "src/run.hpp"
#include "src/run_directory.hpp"
#include "src/signals.hpp"

namespace jamdem {

namespace fs = std::filesystem;

namespace {

std::int64_t unix_now() {
  return std::chrono::duration_cast<std::chrono::seconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

std::string hostname() {
  char buf[256] = {0};
  ::gethostname(buf, sizeof buf - 1);
  return buf;
}

}  // namespace

int run_task(const Campaign& c, const CampaignRun& r) {
  install_stop_handlers();  // before anything slow: a signal now still checkpoints
  const fs::path run = c.run_dir(r);
  if (RunDirectory::locked(run)) {
    std::cerr << "jamdem campaign: run '" << r.name << "' is being written by another process; left alone\n";
    return kTaskBusy;
  }
  // Everything this task prints goes to the run's log, every attempt appended.
  if (const int fd = ::open(c.log_file(r).c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644); fd >= 0) {
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    ::close(fd);
  }
  TaskRecord t = read_task(c, r);
  t.attempts += 1;
  t.outcome = "running";
  t.error.clear();
  t.host = hostname();
  t.pid = ::getpid();
  t.started = unix_now();
  t.ended = 0;
  t.isa = isa_in_use();
  if (const char* restarts = std::getenv("SLURM_RESTART_COUNT")) t.requeues = std::atoll(restarts);
  if (const char* job = std::getenv("SLURM_ARRAY_JOB_ID"))
    t.slurm_job = std::string(job) + "_" + (std::getenv("SLURM_ARRAY_TASK_ID") ? std::getenv("SLURM_ARRAY_TASK_ID") : "?");
  write_task(c, r, t);
  int exit = kTaskDone;
  try {
    const RunOptions options{false};  // the campaign fixes the threads: no adapting
    RunResult result;
    if (!list_checkpoints(run).empty()) {
      // at the campaign's skin, which a plan may change (src/campaign_dir.hpp)
      result = resume_run(run, options, parse_profile(r.profile, r.name).numerics.skin);
    } else {
      // Nothing to resume: a run killed before its first checkpoint starts again.
      std::error_code ec;
      const bool leftovers = fs::exists(run, ec) && !fs::is_empty(run, ec);
      result = start_run(parse_profile(r.profile, (c.dir / "profiles" / (r.name + ".toml")).string()), run,
                            leftovers, options);
    }
    if (result.stopped_by) {
      exit = kTaskStopped;
      t.outcome = "stopped";
    } else {
      if (!fs::exists(run / "summary.toml")) analyze_run(run);  // a kill between the last checkpoint and it
      t.outcome = "done";
    }
  } catch (const std::exception& e) {
    std::cerr << "jamdem campaign: run '" << r.name << "' failed: " << e.what() << '\n';
    exit = kTaskFailed;
    t.outcome = "failed";
    t.error = e.what();
  }
  t.ended = unix_now();
  write_task(c, r, t);
  return exit;
}

}  // namespace jamdem
