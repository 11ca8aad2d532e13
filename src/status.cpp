#include "src/status.hpp"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <toml++/toml.h>

#include "src/checkpoint.hpp"
#include "src/run_directory.hpp"

namespace jamdem {

namespace fs = std::filesystem;

void write_status(const fs::path& run, const RunStatus& s) {
  toml::table t{{"phase", s.phase},
                {"step", s.step},
                {"total_steps", s.total_steps},
                {"phi", s.phi},
                {"pressure", s.pressure},
                {"energy_ratio", s.energy_ratio},
                {"particle_steps_per_second", s.particle_steps_per_second},
                {"eta_seconds", s.eta_seconds},
                {"wall_seconds", s.wall_seconds},
                {"last_checkpoint_step", s.last_checkpoint_step},
                {"pid", s.pid},
                {"updated", s.updated}};
  const fs::path tmp = run / "status.toml.tmp";
  {
    std::ofstream out(tmp);
    out << t << '\n';
    if (!out) return;  // status is a convenience: never stop a run for it
  }
  std::error_code ec;
  fs::rename(tmp, run / "status.toml", ec);
}

std::string format_duration(double s) {
  char buf[64];
  if (!std::isfinite(s))
    return "?";
  else if (s < 120)
    std::snprintf(buf, sizeof buf, "%.0fs", s);
  else if (s < 7200)
    std::snprintf(buf, sizeof buf, "%.0fm%02.0fs", std::floor(s / 60), std::floor(std::fmod(s, 60)));
  else
    std::snprintf(buf, sizeof buf, "%.0fh%02.0fm", std::floor(s / 3600), std::floor(std::fmod(s, 3600) / 60));
  return buf;
}

std::optional<RunStatus> read_status(const fs::path& run) {
  if (!fs::exists(run / "status.toml")) return std::nullopt;
  try {
    const toml::table t = toml::parse_file((run / "status.toml").string());
    auto num = [&](const char* k) { return t[k].value<double>().value_or(0); };
    auto integer = [&](const char* k, std::int64_t fallback) { return t[k].value<std::int64_t>().value_or(fallback); };
    RunStatus s;
    s.phase = t["phase"].value<std::string>().value_or("?");
    s.step = integer("step", 0);
    s.total_steps = integer("total_steps", 0);
    s.phi = num("phi");
    s.pressure = num("pressure");
    s.energy_ratio = num("energy_ratio");
    s.particle_steps_per_second = num("particle_steps_per_second");
    s.eta_seconds = num("eta_seconds");
    s.wall_seconds = num("wall_seconds");
    s.last_checkpoint_step = integer("last_checkpoint_step", -1);
    s.pid = integer("pid", 0);
    s.updated = integer("updated", 0);
    return s;
  } catch (const toml::parse_error&) {
    return std::nullopt;
  }
}

std::string describe_run(const fs::path& run) {
  if (!fs::exists(run / "profile.toml")) throw RunDirectoryError("'" + run.string() + "' holds no jamdem run");
  const double now = static_cast<double>(std::chrono::duration_cast<std::chrono::seconds>(
                                              std::chrono::system_clock::now().time_since_epoch())
                                              .count());
  const bool alive = RunDirectory::locked(run);
  std::string out = "run " + run.string() + ": " + (alive ? "running" : "not running") + "\n";
  char line[512];
  const std::optional<RunStatus> s = read_status(run);
  if (s) {
    std::snprintf(line, sizeof line,
                  "  phase %s, step %lld of %lld (%.1f%%)\n  phi %.5f  p %.4g  K %.3g\n"
                  "  %.3g particle-steps/s, ETA %s (as of %s ago, pid %lld); %s of wall time over its sittings\n",
                  s->phase.c_str(), static_cast<long long>(s->step), static_cast<long long>(s->total_steps),
                  s->total_steps > 0 ? 100.0 * static_cast<double>(s->step) / static_cast<double>(s->total_steps) : 0.0,
                  s->phi, s->pressure, s->energy_ratio, s->particle_steps_per_second, format_duration(s->eta_seconds).c_str(),
                  format_duration(now - static_cast<double>(s->updated)).c_str(), static_cast<long long>(s->pid),
                  format_duration(s->wall_seconds).c_str());
    out += line;
  } else if (fs::exists(run / "status.toml")) {
    out += "  status.toml is unreadable\n";
  }
  const auto checkpoints = list_checkpoints(run);
  if (checkpoints.empty()) {
    out += "  no checkpoint yet\n";
  } else {
    const auto written = fs::last_write_time(checkpoints.front());
    const double ago = std::chrono::duration<double>(fs::file_time_type::clock::now() - written).count();
    out += "  last checkpoint " + checkpoints.front().filename().string() + ", " + format_duration(ago) + " old\n";
  }
  if (s && s->phase == phase_name(Phase::Done))
    out += "  complete\n";
  else if (!fs::exists(run / "series.h5"))  // what `jamdem import` makes: a state, not a run
    out += "  a state without a series (as `jamdem import` writes one): start a run from it with "
           "`jamdem run --from " + run.string() + "`\n";
  else if (!alive)
    out += "  continue it with: jamdem resume " + run.string() + "\n";
  return out;
}

}  // namespace jamdem
