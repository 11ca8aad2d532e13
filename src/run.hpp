#pragma once
// One run: a new one prepares its state (src/prepare.hpp) and hands it to
// the driver (src/driver.hpp) with a fresh series; a resumed one continues
// from the newest intact checkpoint, bit for bit as if it had never stopped.
// Either writes RUN/summary.toml when it finishes.
#include <filesystem>
#include <optional>

#include "src/branch.hpp"
#include "src/driver.hpp"
#include "src/profile.hpp"
#include "src/state.hpp"

namespace jamdem {

RunResult start_run(const Profile& profile, const std::filesystem::path& out, bool overwrite,
                    const RunOptions& options = {});
// A run that starts from another's checkpoint (src/branch.hpp), into `out`.
RunResult start_branch(const Profile& profile, Branch from, const std::filesystem::path& out, bool overwrite,
                       const RunOptions& options = {});
// `skin`: the neighbour skin of this sitting, in <d>, in place of the
// profile's (no result depends on it; the profile stays as recorded).
RunResult resume_run(const std::filesystem::path& out, const RunOptions& options = {},
                     std::optional<double> skin = std::nullopt);

// RUN's state at `at` as a LAMMPS data file (src/lammps_data.hpp).
void export_lammps(const BranchPoint& at, const std::filesystem::path& data);
// A LAMMPS data file as a run directory holding one finished state, under
// `profile_path` (empty: a profile made from the file) with `overrides`.
void import_lammps(const std::filesystem::path& data, const std::string& profile_path,
                   const std::vector<std::string>& overrides, const std::filesystem::path& out);

// `steps` steps of compression at the profile's rate from a prepared state,
// with output and checkpoints as in a campaign, into `out` (for benchmarks).
RunResult time_compression(const Profile& profile, State st, const std::filesystem::path& out,
                           std::int64_t steps, const RunOptions& options = {});

}  // namespace jamdem
