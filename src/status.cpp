#include "src/status.hpp"

#include <unistd.h>

#include <chrono>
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

namespace {

std::string age(double seconds) {
  char buf[64];
  if (seconds < 120)
    std::snprintf(buf, sizeof buf, "%.0f s", seconds);
  else if (seconds < 7200)
    std::snprintf(buf, sizeof buf, "%.0f min", seconds / 60);
  else
    std::snprintf(buf, sizeof buf, "%.1f h", seconds / 3600);
  return buf;
}

}  // namespace

std::string describe_run(const fs::path& run) {
  if (!fs::exists(run / "profile.toml")) throw RunDirectoryError("'" + run.string() + "' holds no jamdem run");
  const double now = static_cast<double>(std::chrono::duration_cast<std::chrono::seconds>(
                                              std::chrono::system_clock::now().time_since_epoch())
                                              .count());
  const bool alive = RunDirectory::locked(run);
  std::string out = "run " + run.string() + ": " + (alive ? "running" : "not running") + "\n";
  char line[512];
  if (fs::exists(run / "status.toml")) {
    try {
      const toml::table t = toml::parse_file((run / "status.toml").string());
      auto num = [&](const char* k) { return t[k].value<double>().value_or(0); };
      const double step = num("step"), total = num("total_steps");
      std::snprintf(line, sizeof line,
                    "  phase %s, step %.0f of %.0f (%.1f%%)\n  phi %.5f  p %.4g  K %.3g\n"
                    "  %.3g particle-steps/s, ETA %s (as of %s ago, pid %.0f)\n",
                    t["phase"].value<std::string>().value_or("?").c_str(), step, total,
                    total > 0 ? 100 * step / total : 0.0, num("phi"), num("pressure"), num("energy_ratio"),
                    num("particle_steps_per_second"), age(num("eta_seconds")).c_str(),
                    age(now - num("updated")).c_str(), num("pid"));
      out += line;
    } catch (const toml::parse_error&) {
      out += "  status.toml is unreadable\n";
    }
  }
  const auto checkpoints = list_checkpoints(run);
  if (checkpoints.empty()) {
    out += "  no checkpoint yet\n";
  } else {
    const auto written = fs::last_write_time(checkpoints.front());
    const double ago = std::chrono::duration<double>(fs::file_time_type::clock::now() - written).count();
    out += "  last checkpoint " + checkpoints.front().filename().string() + ", " + age(ago) + " old\n";
  }
  const bool complete = out.find("phase done") != std::string::npos;
  if (complete)
    out += "  complete\n";
  else if (!alive)
    out += "  continue it with: jamdem resume " + run.string() + "\n";
  return out;
}

}  // namespace jamdem
