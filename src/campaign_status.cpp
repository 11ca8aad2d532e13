#include "src/campaign_status.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <toml++/toml.h>

#include "src/campaign_slurm.hpp"

namespace jamdem {

namespace {

// Steps of a run done so far.
double steps_done(const RunView& v) {
  if (v.state == RunState::Done) return static_cast<double>(v.total_steps);
  return v.status ? static_cast<double>(std::min(v.status->step, v.total_steps)) : 0.0;
}

double percent(const RunView& v) {
  return v.total_steps > 0 ? 100 * steps_done(v) / static_cast<double>(v.total_steps) : 0;
}

}  // namespace

CampaignReport survey(const Campaign& c) {
  CampaignReport r;
  CampaignTotals& t = r.totals;
  const auto slurm = query_slurm(c);
  for (const CampaignRun& run : c.runs) {
    RunView v = look_at(c, run);
    if (const auto it = slurm.find(r.views.size()); it != slurm.end()) {
      v.scheduler = it->second.state;
      v.task.requeues = std::max(v.task.requeues, it->second.restarts);  // counted before the task restarts
    }
    ++t.runs;
    switch (v.state) {
      case RunState::Done: ++t.done; break;
      case RunState::Running:
        ++t.running;
        if (v.status) t.particle_steps_per_second += v.status->particle_steps_per_second;
        break;
      case RunState::Stopped: ++t.stopped; break;
      case RunState::Failed: ++t.failed; break;
      case RunState::Queued: ++t.queued; break;
    }
    if (v.status) t.wall_seconds += v.status->wall_seconds;
    const double n = static_cast<double>(v.particles);
    t.particle_steps_done += n * steps_done(v);
    t.particle_steps_total += n * static_cast<double>(v.total_steps);
    r.views.push_back(std::move(v));
  }
  const double left = t.particle_steps_total - t.particle_steps_done;
  t.eta_seconds = left <= 0                          ? 0
                  : t.particle_steps_per_second > 0 ? left / t.particle_steps_per_second
                                                     : std::numeric_limits<double>::infinity();
  return r;
}

std::string status_table(const Campaign& c, const CampaignReport& report) {
  std::size_t width = 3;
  for (const CampaignRun& r : c.runs) width = std::max(width, r.name.size());
  char line[1024];
  std::string out = "campaign " + c.dir.string() + " (plan " + c.plan + ", " + std::to_string(c.threads) +
                    " thread" + (c.threads == 1 ? "" : "s") + " per run)\n";
  std::snprintf(line, sizeof line, "%-*s  %-8s %-16s %8s %6s %8s %8s %8s  %s\n", static_cast<int>(width), "run", "state",
                "phase", "phi", "%", "ETA", "wall", "requeues", "note");
  out += line;
  for (std::size_t i = 0; i < c.runs.size(); ++i) {
    const RunView& v = report.views[i];
    const bool has = v.status.has_value();
    std::string note = v.state == RunState::Failed ? v.task.error : v.scheduler.empty() ? "" : "slurm: " + v.scheduler;
    if (note.size() > 160) note = note.substr(0, 157) + "...";
    char phi[32] = "-";
    if (has) std::snprintf(phi, sizeof phi, "%.5f", v.status->phi);
    std::snprintf(line, sizeof line, "%-*s  %-8s %-16s %8s %6.1f %8s %8s %8lld  %s\n", static_cast<int>(width),
                  c.runs[i].name.c_str(), state_name(v.state), has ? v.status->phase.c_str() : "-",
                  phi,
                  percent(v),
                  v.state == RunState::Running && has ? format_duration(v.status->eta_seconds).c_str() : "-",
                  has && v.status->wall_seconds > 0 ? format_duration(v.status->wall_seconds).c_str() : "-",
                  static_cast<long long>(v.task.requeues), note.c_str());
    out += line;
  }
  const CampaignTotals& t = report.totals;
  std::snprintf(line, sizeof line,
                "total: %d runs: %d done, %d running, %d stopped, %d failed, %d queued; %.1f%% of %.3g particle-steps; "
                "%.3g particle-steps/s; ETA %s; %s of run wall time so far\n",
                t.runs, t.done, t.running, t.stopped, t.failed, t.queued,
                t.particle_steps_total > 0 ? 100 * t.particle_steps_done / t.particle_steps_total : 0.0,
                t.particle_steps_total, t.particle_steps_per_second,
                t.eta_seconds == 0 ? "-" : format_duration(t.eta_seconds).c_str(), format_duration(t.wall_seconds).c_str());
  out += line;
  return out;
}

std::string status_toml(const Campaign& c, const CampaignReport& report, bool json) {
  toml::array runs;
  for (std::size_t i = 0; i < c.runs.size(); ++i) {
    const RunView& v = report.views[i];
    toml::table axes;
    for (const auto& [key, value] : c.runs[i].axes) axes.insert(key, value);
    toml::table r{{"name", c.runs[i].name},
                  {"index", static_cast<std::int64_t>(i)},
                  {"axes", axes},
                  {"state", state_name(v.state)},
                  {"percent", percent(v)},
                  {"steps", static_cast<std::int64_t>(steps_done(v))},
                  {"total_steps", v.total_steps},
                  {"attempts", v.task.attempts},
                  {"requeues", v.task.requeues},
                  {"directory", c.run_dir(c.runs[i]).string()}};
    if (v.status) {
      r.insert("phase", v.status->phase);
      r.insert("phi", v.status->phi);
      r.insert("particle_steps_per_second", v.status->particle_steps_per_second);
      r.insert("wall_seconds", v.status->wall_seconds);
      if (v.state == RunState::Running) r.insert("eta_seconds", v.status->eta_seconds);
    }
    if (!v.task.error.empty()) r.insert("error", v.task.error);
    if (!v.task.slurm_job.empty()) r.insert("slurm_job", v.task.slurm_job);
    if (!v.scheduler.empty()) r.insert("slurm_state", v.scheduler);
    if (!v.task.host.empty()) r.insert("host", v.task.host);
    runs.push_back(r);
  }
  const CampaignTotals& t = report.totals;
  toml::table totals{{"runs", t.runs},
                     {"done", t.done},
                     {"running", t.running},
                     {"stopped", t.stopped},
                     {"failed", t.failed},
                     {"queued", t.queued},
                     {"particle_steps_done", t.particle_steps_done},
                     {"particle_steps_total", t.particle_steps_total},
                     {"particle_steps_per_second", t.particle_steps_per_second},
                     {"wall_seconds", t.wall_seconds}};
  if (std::isfinite(t.eta_seconds)) totals.insert("eta_seconds", t.eta_seconds);
  const toml::table all{{"campaign", toml::table{{"directory", c.dir.string()}, {"plan", c.plan}}},
                        {"totals", totals},
                        {"run", runs}};
  std::ostringstream out;
  if (json)
    out << toml::json_formatter(all) << "\n";
  else
    out << all << "\n";
  return out.str();
}

}  // namespace jamdem
