#pragma once
// `jamdem campaign status DIR`: every run's state, phase, phi, progress, ETA,
// requeues and last error, and the campaign's totals, as a table for people
// or as TOML / JSON for scripts.
#include <string>
#include <vector>

#include "src/campaign_dir.hpp"

namespace jamdem {

struct CampaignTotals {
  int runs = 0, done = 0, running = 0, stopped = 0, failed = 0, queued = 0;
  double particle_steps_done = 0, particle_steps_total = 0;
  double particle_steps_per_second = 0;  // summed over the running runs
  double eta_seconds = 0;                // at that speed; inf when nothing runs
  double wall_seconds = 0;               // the runs' wall time over all their sittings (RunStatus::wall_seconds)
};

struct CampaignReport {
  std::vector<RunView> views;  // as c.runs
  CampaignTotals totals;
};
CampaignReport survey(const Campaign& c);

std::string status_table(const Campaign& c, const CampaignReport& report);
std::string status_toml(const Campaign& c, const CampaignReport& report, bool json);

}  // namespace jamdem
