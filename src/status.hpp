#pragma once
// RUN/status.toml: where a run stands, rewritten atomically at every progress
// line, read by `jamdem status`.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

namespace jamdem {

struct RunStatus {
  std::string phase;
  std::int64_t step = 0;
  std::int64_t total_steps = 0;
  double phi = 0;
  double pressure = 0;
  double energy_ratio = 0;
  double particle_steps_per_second = 0;
  double eta_seconds = 0;
  // The run's wall time over all its sittings so far (a resume adds to the
  // last status's, work lost to a kill included): what the run has cost.
  double wall_seconds = 0;
  std::int64_t last_checkpoint_step = -1;
  std::int64_t pid = 0;
  std::int64_t updated = 0;  // unix time
};

void write_status(const std::filesystem::path& run, const RunStatus& s);
// RUN/status.toml, or nothing where it is missing or unreadable.
std::optional<RunStatus> read_status(const std::filesystem::path& run);

// "42s", "12m05s", "3h20m", or "?" when not finite: for progress lines,
// ETAs and ages.
std::string format_duration(double seconds);

// The text `jamdem status RUN` prints (throws when RUN holds no run).
std::string describe_run(const std::filesystem::path& run);

}  // namespace jamdem
