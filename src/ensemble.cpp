#include "src/ensemble.hpp"

#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <toml++/toml.h>

#include "src/analysis.hpp"

namespace jamdem {

namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Mean, standard error and the values; NaNs (a run that never jammed, say)
// are counted in `values` but not in the statistics.
toml::table statistics(const std::vector<double>& values) {
  double sum = 0;
  int n = 0;
  for (double v : values)
    if (std::isfinite(v)) sum += v, ++n;
  const double mean = n > 0 ? sum / n : kNaN;
  double squares = 0;
  for (double v : values)
    if (std::isfinite(v)) squares += (v - mean) * (v - mean);
  const double sem = n > 1 ? std::sqrt(squares / (n - 1) / n) : kNaN;
  toml::array all;
  for (double v : values) all.push_back(v);
  return toml::table{{"mean", mean}, {"sem", sem}, {"n", n}, {"values", all}};
}

toml::array array_of(const std::vector<double>& v) {
  toml::array a;
  for (double x : v) a.push_back(x);
  return a;
}

struct Member {
  const CampaignRun* run;
  std::string seed;
};

// The ensemble a run belongs to: its name without its seed part.
std::string ensemble_name(const CampaignRun& r) {
  std::string seed;
  for (const auto& [key, value] : r.axes)
    if (key == "scene.seed") seed = "seed-" + value;
  std::string name, part;
  std::stringstream parts(r.name);
  while (std::getline(parts, part, '_'))
    if (part != seed) name += (name.empty() ? "" : "_") + part;
  return name.empty() || name == "run" ? "all" : name;
}

}  // namespace

std::string analyze_campaign(const Campaign& c) {
  std::map<std::string, std::vector<Member>> ensembles;
  std::vector<std::string> order;
  for (const CampaignRun& r : c.runs) {
    const std::string name = ensemble_name(r);
    if (!ensembles.count(name)) order.push_back(name);
    std::string seed = "?";
    for (const auto& [key, value] : r.axes)
      if (key == "scene.seed") seed = value;
    ensembles[name].push_back({&r, seed});
  }

  toml::array out;
  std::ostringstream text;
  for (const std::string& name : order) {
    std::vector<double> phi_J, C_J, phi_iso, p0, rate;
    std::map<int, std::vector<double>> B, K_over_Ka;
    std::vector<double> sizes, waits, drops;
    toml::array seeds, runs, left_out;
    for (const Member& m : ensembles[name]) {
      const fs::path run = c.run_dir(*m.run);
      if (look_at(c, *m.run).state != RunState::Done || !fs::exists(run / "summary.toml")) {
        left_out.push_back(m.run->name);
        continue;
      }
      const toml::table s = toml::parse_file((run / "summary.toml").string());
      seeds.push_back(m.seed);
      runs.push_back(run.string());
      const double J = s.at_path("jamming.phi_J").value_or(kNaN);
      phi_J.push_back(J);
      C_J.push_back(s.at_path("jamming.coordination_nonrattler").value_or(kNaN));
      phi_iso.push_back(s.at_path("jamming.phi_isostatic").value_or(kNaN));
      const toml::array* lines = s["state_line"].as_array();
      p0.push_back(lines && !lines->empty() ? (*lines)[0].as_table()->at_path("p0_reduced").value_or(kNaN) : kNaN);
      const auto columns =
          read_series_columns(run, {"series/phi", "events/phi_start", "events/phi_end", "events/participant_fraction",
                                    "events/pressure_before", "events/pressure_after", "events/truncated"});
      const std::vector<double>&phi = columns[0], &from = columns[1], &to = columns[2], &fraction = columns[3],
                                 &before = columns[4], &after = columns[5], &truncated = columns[6];
      const double d_over_k = [&] {  // reduced pressure: p <d>/k_n, from the run's profile
        const Profile p = parse_profile(m.run->profile, m.run->name);
        return p.scene.mean_diameter / p.scene.material.stiffness;
      }();
      int complete = 0;
      for (std::size_t e = 0; e < from.size(); ++e) {
        if (e < truncated.size() && truncated[e] != 0) continue;
        ++complete;
        sizes.push_back(fraction[e]);
        drops.push_back((before[e] - after[e]) * d_over_k);
        if (e > 0) waits.push_back(from[e] - to[e - 1]);
      }
      const double span = phi.empty() || !std::isfinite(J) ? kNaN : phi.back() - J;
      rate.push_back(span > 0 ? complete / span : kNaN);
      if (const toml::array* decades = s["K_baseline"].as_array())
        for (const toml::node& n : *decades) {
          const toml::table& d = *n.as_table();
          const int decade = static_cast<int>(d["phi_minus_phi_J_decade"].value_or(std::int64_t{0}));
          K_over_Ka[decade].push_back(d["median_K_over_K_a"].value_or(kNaN));
          B[decade].push_back(d["median_B_reduced"].value_or(kNaN));
        }
    }
    toml::array decades;
    for (const auto& [decade, k] : K_over_Ka)
      decades.push_back(toml::table{{"phi_minus_phi_J_decade", decade},
                                    {"B_reduced", statistics(B[decade])},
                                    {"K_over_K_a", statistics(k)}});
    toml::table e{{"name", name},
                  {"seeds", seeds},
                  {"runs", runs},
                  {"not_done", left_out},
                  {"phi_J", statistics(phi_J)},
                  {"coordination_nonrattler_at_phi_J", statistics(C_J)},
                  {"phi_isostatic", statistics(phi_iso)},
                  {"p0_reduced", statistics(p0)},
                  {"events_per_unit_phi", statistics(rate)},
                  {"decade", decades},
                  {"pooled", toml::table{{"participant_fraction", array_of(sizes)},
                                         {"waiting_strain", array_of(waits)},
                                         {"pressure_drop_reduced", array_of(drops)}}}};
    out.push_back(e);
    auto line = [&](const char* what, const std::vector<double>& v) {
      const toml::table t = statistics(v);
      char buf[256];
      std::snprintf(buf, sizeof buf, "  %-34s %.6g +- %.2g (n = %lld)\n", what, t["mean"].value_or(kNaN),
                    t["sem"].value_or(kNaN), static_cast<long long>(t["n"].value_or(std::int64_t{0})));
      text << buf;
    };
    text << "ensemble " << name << ": " << seeds.size() << " seeds done"
         << (left_out.empty() ? "" : ", " + std::to_string(left_out.size()) + " runs not done (left out)") << "\n";
    line("phi_J (K falls through 1)", phi_J);
    line("C* at phi_J", C_J);
    line("phi where C* reaches 6", phi_iso);
    line("first state line p0 <d>/k_n", p0);
    line("events per unit phi after phi_J", rate);
    text << "  pooled: " << sizes.size() << " events, " << waits.size() << " waiting strains\n";
  }
  std::ostringstream file;
  file << "# jamdem campaign analyze: ensembles over seeds (definitions in src/ensemble.hpp)\n"
       << toml::table{{"campaign", c.dir.string()}, {"ensemble", out}} << "\n";
  std::ofstream(c.dir / "ensemble.toml") << file.str();
  return text.str() + "written: " + (c.dir / "ensemble.toml").string() + "\n";
}

}  // namespace jamdem
