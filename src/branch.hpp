#pragma once
// Branching (`jamdem run --from RUN[:step=S]`): a new run that starts its
// compression from another run's checkpoint (or from a state `jamdem import`
// made of a LAMMPS data file), with positions, velocities and
// box as they were there, and its own profile's protocol from there on.
//
// The scene must be the parent's: every scene.* and contact.* key equal.
// Everything else may change: the rate, phi_end, the time step, the skin,
// the driving, the output, snapshot and event settings (the preparation keys
// describe a preparation a branch does not run). A branch at the parent's
// driving, rate and dt
// keeps the parent's compression clock (L(t) from the same phase start), so
// with an unchanged profile it is, bit for bit, the continuation of the
// parent from that checkpoint; at another rate or dt the compression starts
// afresh at the branch point's box, the last displacements scaled to the new
// dt. The branch's series.h5 records where it came from (branch_of,
// branch_checkpoint, branch_step, branch_phi, branch_revision,
// branch_content_hash).
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>

#include "src/checkpoint.hpp"
#include "src/profile.hpp"
#include "src/state.hpp"

namespace jamdem {

struct BranchError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// "RUN" (its newest intact checkpoint: the final state of a finished run),
// "RUN:step=S" (its kept checkpoint of step S), "RUN:snapshot=K" (its
// snapshot K: positions, diameters and velocities in the profile's units,
// so the branch starts from them to rounding, at the snapshot's box, as a
// new compression; the event detector starts afresh) or "RUN:phi=X" (the
// snapshot whose phi is nearest X, within 0.005; the earliest of equals).
struct BranchPoint {
  std::filesystem::path run;
  std::optional<std::int64_t> step;
  std::optional<std::int64_t> snapshot;
  std::optional<double> phi;
};
BranchPoint parse_branch_point(const std::string& spec);

// The snapshot of `run` whose phi is nearest `phi` (RUN:phi=X).
std::int64_t snapshot_nearest(const std::filesystem::path& run, double phi);

// RUN/profile.toml, as recorded (its checkpoints are bound to it).
std::string parent_profile_text(const BranchPoint& at);
// The profile a branch inherits when it names none: RUN's, less its skin,
// which the branch derives anew for its own rate (no bit depends on it).
std::string inherited_profile_text(const BranchPoint& at);

// The checkpoint `at` names, read and verified (also what `jamdem export` writes out).
Loaded read_branch_point(const BranchPoint& at);

struct Branch {
  State state;  // ready for the driver: in the compression phase
  std::filesystem::path parent;      // the parent run, absolute
  std::filesystem::path checkpoint;  // the checkpoint it starts from
  std::int64_t step = 0;
  double phi = 0;
  std::string revision;  // of the jamdem that wrote the checkpoint
  std::int64_t content_hash = 0;
  bool continues_clock = false;  // the parent's driving, rate and dt: its compression clock goes on
};

// The parent's state at `at`, checked against `child` and set up for its
// protocol. Throws BranchError naming the problem and the fix, before
// anything is written.
Branch load_branch(const BranchPoint& at, const Profile& child);

}  // namespace jamdem
