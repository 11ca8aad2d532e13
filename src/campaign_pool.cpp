#include "src/campaign_pool.hpp"

#include <fnmatch.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <deque>
#include <iostream>
#include <map>
#include <thread>

#include "src/campaign_status.hpp"
#include "src/campaign_task.hpp"
#include "src/ensemble.hpp"
#include "src/signals.hpp"

namespace jamdem {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

// Start `jamdem campaign task DIR --run NAME` (it writes to the run's log).
// The child is killed when the pool dies, whatever kills it.
pid_t start_task(const fs::path& exe, const Campaign& c, const CampaignRun& r, int threads) {
  const pid_t parent = ::getpid();
  const std::string dir = c.dir.string(), t = std::to_string(threads);
  const pid_t pid = ::fork();
  if (pid != 0) return pid;
  // The child: only async-signal-safe calls until exec.
  ::prctl(PR_SET_PDEATHSIG, SIGKILL);
  if (::getppid() != parent) ::_exit(127);  // the pool died before prctl
  ::setenv("OMP_NUM_THREADS", t.c_str(), 1);
  const char* argv[] = {exe.c_str(), "campaign", "task", dir.c_str(), "--run", r.name.c_str(), nullptr};
  ::execv(exe.c_str(), const_cast<char* const*>(argv));
  ::_exit(127);
}

std::string exit_text(int status) {
  if (WIFSIGNALED(status)) return std::string("killed by signal ") + std::to_string(WTERMSIG(status));
  return "exit status " + std::to_string(WEXITSTATUS(status));
}

}  // namespace

int run_pool(const Campaign& c, const PoolOptions& options) {
  install_stop_handlers();
  const fs::path exe = fs::read_symlink("/proc/self/exe");
  std::deque<const CampaignRun*> queue;
  const CampaignReport before = survey(c);
  const auto chosen = [&](const CampaignRun& r) {
    return options.only.empty() || std::any_of(options.only.begin(), options.only.end(), [&](const std::string& p) {
             return ::fnmatch(p.c_str(), r.name.c_str(), 0) == 0;
           });
  };
  std::size_t matched = 0, left_out = 0;  // left out: not done, not chosen
  for (std::size_t i = 0; i < c.runs.size(); ++i) {
    const RunState s = before.views[i].state;
    if (!chosen(c.runs[i])) {
      left_out += s != RunState::Done;
      continue;
    }
    ++matched;
    if (s == RunState::Running)
      std::cerr << "campaign: " << c.runs[i].name << " is running in another process (lock held); left to it\n";
    else if (s != RunState::Done)
      queue.push_back(&c.runs[i]);
  }
  if (matched == 0)
    throw CampaignError("--only matches no run of the campaign in '" + c.dir.string() + "'; `jamdem campaign status " +
                        c.dir.string() + "` lists the names");
  std::cerr << "campaign " << c.dir.string() << ": " << c.runs.size() << " runs, " << before.totals.done
            << " done, " << queue.size() << " to run"
            << (left_out ? " (" + std::to_string(left_out) + " left out by --only)" : std::string()) << ", "
            << options.jobs << " at a time with " << options.threads << " thread" << (options.threads == 1 ? "" : "s")
            << " each\n";

  std::map<pid_t, const CampaignRun*> running;
  std::vector<std::string> failures;
  bool forwarded = false;
  auto last_progress = Clock::now();
  while (!running.empty() || (!queue.empty() && !stop_requested())) {
    while (!stop_requested() && !queue.empty() && static_cast<int>(running.size()) < options.jobs) {
      const CampaignRun* r = queue.front();
      queue.pop_front();
      const pid_t pid = start_task(exe, c, *r, options.threads);
      if (pid < 0) {
        failures.push_back(r->name + ": could not start its task (fork failed)");
        continue;
      }
      running[pid] = r;
      std::cerr << "campaign: started " << r->name << " (pid " << pid << ", log " << c.log_file(*r).string() << ")\n";
    }
    if (stop_requested() && !forwarded) {
      std::cerr << "campaign: " << signal_name(stop_requested()) << ": every running run checkpoints and stops; "
                << "run the same command again to continue\n";
      for (const auto& [pid, r] : running) ::kill(pid, SIGTERM);
      forwarded = true;
    }
    int status = 0;
    const pid_t pid = ::waitpid(-1, &status, WNOHANG);
    if (pid > 0 && running.count(pid)) {
      const CampaignRun& r = *running[pid];
      running.erase(pid);
      const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      if (code == kTaskDone) {
        std::cerr << "campaign: " << r.name << " done\n";
      } else if (code == kTaskStopped) {
        std::cerr << "campaign: " << r.name << " stopped with a checkpoint\n";
      } else if (code == kTaskBusy) {
        std::cerr << "campaign: " << r.name << " is running in another process; left to it\n";
      } else {
        TaskRecord t = read_task(c, r);
        if (code != kTaskFailed) {  // it died without saying why
          t.outcome = "failed";
          t.error = "the task died (" + exit_text(status) + "); see " + c.log_file(r).string();
          write_task(c, r, t);
        }
        failures.push_back(r.name + ": " + t.error);
        std::cerr << "campaign: " << r.name << " FAILED: " << t.error << "\n";
      }
      continue;
    }
    if (Clock::now() - last_progress >= std::chrono::duration<double>(options.progress_every_s)) {
      const CampaignTotals t = survey(c).totals;
      std::fprintf(stderr,
                   "campaign: %d done, %d running, %zu queued, %d failed; %.1f%%, %.3g particle-steps/s, ETA %s\n",
                   t.done, t.running, queue.size(), t.failed,
                   t.particle_steps_total > 0 ? 100 * t.particle_steps_done / t.particle_steps_total : 0.0,
                   t.particle_steps_per_second, format_duration(t.eta_seconds).c_str());
      last_progress = Clock::now();
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  const CampaignReport after = survey(c);
  std::cerr << status_table(c, after);
  if (!failures.empty()) {
    std::cerr << "campaign: " << failures.size() << " run(s) failed:\n";
    for (const std::string& f : failures) std::cerr << "  " << f << "\n";
    return 1;
  }
  std::size_t chosen_undone = 0;
  for (std::size_t i = 0; i < c.runs.size(); ++i)
    if (chosen(c.runs[i]) && after.views[i].state != RunState::Done) ++chosen_undone;
  if (chosen_undone > 0) {
    std::cerr << "campaign: stopped; continue with the same command\n";
    return kTaskStopped;
  }
  if (after.totals.done < after.totals.runs) {  // --only's runs are done, the others wait
    std::cerr << "campaign: the runs --only chose are done; " << after.totals.runs - after.totals.done
              << " others wait (run without --only for them)\n";
    return 0;
  }
  // A finished campaign writes its ensemble statistics, as a finished run
  // writes its summary; a failure there is reported, not fatal.
  try {
    std::cerr << analyze_campaign(c);
  } catch (const std::exception& e) {
    std::cerr << "campaign: ensemble.toml not written (" << e.what() << "); run `jamdem campaign analyze "
              << c.dir.string() << "`\n";
  }
  return 0;
}

}  // namespace jamdem
