#include "src/campaign_dir.hpp"

#include <algorithm>
#include <fstream>
#include <iostream>
#include <map>
#include <set>
#include <sstream>
#include <toml++/toml.h>

#include "src/durable.hpp"
#include "src/phase_plan.hpp"
#include "src/run_directory.hpp"
#include "src/state.hpp"

namespace jamdem {

namespace fs = std::filesystem;

namespace {

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Written whole or not at all.
void write_durably(const fs::path& file, const std::string& text) {
  const fs::path tmp = file.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    out << text;
    if (!out) throw CampaignError("cannot write '" + tmp.string() + "': is the disk full or read-only?");
  }
  publish(tmp, file);
}

std::string campaign_toml(const Campaign& c) {
  toml::array runs;
  for (std::size_t i = 0; i < c.runs.size(); ++i) {
    toml::table axes;
    for (const auto& [key, value] : c.runs[i].axes) axes.insert(key, value);
    runs.push_back(toml::table{{"index", static_cast<std::int64_t>(i)}, {"name", c.runs[i].name}, {"axes", axes}});
  }
  toml::table t{{"campaign", toml::table{{"plan", c.plan}, {"threads", c.threads}}}, {"run", runs}};
  std::ostringstream out;
  out << "# jamdem campaign: the runs of the plan (see README, Campaigns); do not edit\n" << t << "\n";
  return out.str();
}

}  // namespace

const CampaignRun& Campaign::find(const std::string& name) const {
  for (const CampaignRun& r : runs)
    if (r.name == name) return r;
  throw CampaignError("campaign '" + dir.string() + "' has no run '" + name + "'; `jamdem campaign status " +
                      dir.string() + "` lists them");
}

Campaign read_campaign(const fs::path& dir) {
  const fs::path file = dir / "campaign.toml";
  if (!fs::exists(file))
    throw CampaignError("'" + dir.string() + "' holds no campaign (no campaign.toml); start one with "
                        "`jamdem campaign run PLAN --out " + dir.string() + "`");
  Campaign c;
  c.dir = dir;
  try {
    const toml::table t = toml::parse_file(file.string());
    c.plan = t.at_path("campaign.plan").value_or(std::string());
    c.threads = static_cast<int>(t.at_path("campaign.threads").value_or(std::int64_t{1}));
    if (const toml::array* runs = t["run"].as_array())
      for (const toml::node& n : *runs) {
        const toml::table& r = *n.as_table();
        CampaignRun run;
        run.name = r["name"].value_or(std::string());
        if (const toml::table* axes = r["axes"].as_table())
          for (const auto& [key, value] : *axes) run.axes.emplace_back(std::string(key.str()), value.value_or(std::string()));
        run.profile = read_text(dir / "profiles" / (run.name + ".toml"));
        if (run.name.empty() || run.profile.empty())
          throw CampaignError("'" + file.string() + "': run '" + run.name + "' has no profile in profiles/");
        c.runs.push_back(std::move(run));
      }
  } catch (const toml::parse_error& e) {
    throw CampaignError("'" + file.string() + "' is damaged (" + std::string(e.description()) +
                        "); the runs in runs/ are intact: write the campaign anew in another --out");
  }
  return c;
}

Campaign open_campaign(const Plan& plan, const fs::path& dir, bool add) {
  Campaign wanted;
  wanted.dir = dir;
  wanted.plan = fs::absolute(plan.source).lexically_normal().string();
  wanted.threads = plan.threads > 0 ? plan.threads : 1;
  for (const PlannedRun& r : plan.runs) wanted.runs.push_back({r.name, r.axes, r.profile.resolved});

  std::error_code ec;
  const bool fresh = !fs::exists(dir / "campaign.toml");
  if (fresh && fs::exists(dir, ec) && !fs::is_empty(dir, ec))
    throw CampaignError("'" + dir.string() + "' already holds files but no campaign; choose another --out");
  Campaign c = fresh ? wanted : read_campaign(dir);
  if (!fresh) {
    std::string changed, missing, added;
    std::vector<const CampaignRun*> retuned;  // the plan changes only their skin
    std::set<std::string> planned;
    for (const CampaignRun& r : wanted.runs) planned.insert(r.name);
    for (const CampaignRun& r : c.runs)
      if (!planned.count(r.name)) missing += "\n  " + r.name;
    for (const CampaignRun& w : wanted.runs) {
      const auto it = std::find_if(c.runs.begin(), c.runs.end(), [&](const CampaignRun& r) { return r.name == w.name; });
      if (it == c.runs.end()) {
        added += "\n  " + w.name;
        continue;
      }
      // The stored profile under today's defaults: a key added to jamdem
      // since the campaign began changes no run.
      const std::string stored = parse_profile(it->profile, it->name).resolved;
      if (stored == w.profile) continue;
      const std::string keys = profile_differences(stored, w.profile);
      // A new skin changes no bit: every run takes it, a started one from
      // its next sitting (the task resumes it at the campaign's skin).
      if (!keys.empty() && profile_differences(stored, w.profile, {}, true).empty()) {
        retuned.push_back(&w);
        continue;
      }
      changed += "\n  " + w.name + ": " + (keys.empty() ? "the profile text" : keys);
    }
    const std::string fix = "; nothing was changed. Keep the plan as it was, or start the new plan in another --out";
    if (!changed.empty() || !missing.empty())
      throw CampaignError("the plan '" + plan.source + "' differs from the campaign in '" + dir.string() + "'" +
                          (changed.empty() ? "" : ": these runs would change:" + changed) +
                          (missing.empty() ? "" : "\nthese runs are not in the plan any more:" + missing) + "\n" + fix);
    if (!added.empty() && !add)
      throw CampaignError("the plan '" + plan.source + "' adds runs to the campaign in '" + dir.string() + "':" +
                          added + "\npass --add to add them (the runs there stay as they are)" + fix);
    for (const CampaignRun* w : retuned) {
      CampaignRun& r = *std::find_if(c.runs.begin(), c.runs.end(), [&](const CampaignRun& x) { return x.name == w->name; });
      write_durably(dir / "profiles" / (r.name + ".toml"), w->profile);
      r.profile = w->profile;
    }
    if (!retuned.empty())
      std::cout << "campaign: the plan changes only " << kResultNeutralKey << " of " << retuned.size()
                << " runs, which no result depends on: they take the plan's, a started one from its next sitting\n";
    if (added.empty()) return c;
    for (const CampaignRun& w : wanted.runs)
      if (std::none_of(c.runs.begin(), c.runs.end(), [&](const CampaignRun& r) { return r.name == w.name; }))
        c.runs.push_back(w);
  }
  for (const char* sub : {"profiles", "runs", "logs", "tasks"})
    if (!fs::create_directories(dir / sub, ec) && ec)
      throw CampaignError("cannot create '" + (dir / sub).string() + "': " + ec.message() + "; choose a writable --out");
  for (const CampaignRun& r : c.runs)
    if (!fs::exists(dir / "profiles" / (r.name + ".toml"))) write_durably(dir / "profiles" / (r.name + ".toml"), r.profile);
  if (fresh) write_durably(dir / "plan.toml", plan.text);
  write_durably(dir / "campaign.toml", campaign_toml(c));  // last: a campaign exists once this does
  return c;
}

TaskRecord read_task(const Campaign& c, const CampaignRun& r) {
  TaskRecord t;
  if (!fs::exists(c.task_file(r))) return t;
  try {
    const toml::table f = toml::parse_file(c.task_file(r).string());
    t.attempts = f["attempts"].value_or(std::int64_t{0});
    t.requeues = f["requeues"].value_or(std::int64_t{0});
    t.outcome = f["outcome"].value_or(std::string());
    t.error = f["error"].value_or(std::string());
    t.host = f["host"].value_or(std::string());
    t.slurm_job = f["slurm_job"].value_or(std::string());
    t.isa = f["isa"].value_or(std::string());
    t.pid = f["pid"].value_or(std::int64_t{0});
    t.started = f["started"].value_or(std::int64_t{0});
    t.ended = f["ended"].value_or(std::int64_t{0});
  } catch (const toml::parse_error&) {
    t.outcome = "unknown";  // written atomically: only a hand edit can damage it
  }
  return t;
}

void write_task(const Campaign& c, const CampaignRun& r, const TaskRecord& t) {
  toml::table f{{"attempts", t.attempts}, {"requeues", t.requeues}, {"outcome", t.outcome}, {"error", t.error},
                {"host", t.host},         {"slurm_job", t.slurm_job}, {"isa", t.isa},       {"pid", t.pid},
                {"started", t.started},   {"ended", t.ended}};
  std::ostringstream out;
  out << f << "\n";
  write_durably(c.task_file(r), out.str());
}

const char* state_name(RunState s) {
  switch (s) {
    case RunState::Queued: return "queued";
    case RunState::Running: return "running";
    case RunState::Stopped: return "stopped";
    case RunState::Failed: return "failed";
    case RunState::Done: return "done";
  }
  return "?";
}

RunView look_at(const Campaign& c, const CampaignRun& r) {
  RunView v;
  const fs::path run = c.run_dir(r);
  v.status = read_status(run);
  v.task = read_task(c, r);
  const Profile profile = parse_profile(r.profile, c.dir.string() + "/profiles/" + r.name + ".toml");
  v.total_steps = protocol_steps(profile);
  v.particles = profile.scene.particles;
  if (RunDirectory::locked(run))
    v.state = RunState::Running;
  else if (v.task.outcome == "done" || (v.status && v.status->phase == phase_name(Phase::Done)))
    v.state = RunState::Done;
  else if (v.task.outcome == "failed")
    v.state = RunState::Failed;
  else if (fs::exists(run / "profile.toml") || v.task.attempts > 0)
    v.state = RunState::Stopped;
  return v;
}

}  // namespace jamdem
