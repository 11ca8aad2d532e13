#include "src/branch.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>
#include <toml++/toml.h>

#include "src/checkpoint.hpp"
#include "src/format.hpp"
#include "src/h5.hpp"
#include "src/lammps_data.hpp"
#include "src/phase_plan.hpp"
#include "src/prepare.hpp"
#include "src/run_directory.hpp"
#include "src/snapshots.hpp"

namespace jamdem {

namespace fs = std::filesystem;

BranchPoint parse_branch_point(const std::string& spec) {
  BranchPoint at;
  const std::size_t colon = spec.rfind(':');
  const std::string tail = colon == std::string::npos ? "" : spec.substr(colon + 1);
  const bool with_step = tail.rfind("step=", 0) == 0, with_snapshot = tail.rfind("snapshot=", 0) == 0,
             with_phi = tail.rfind("phi=", 0) == 0;
  at.run = fs::path(with_step || with_snapshot || with_phi ? spec.substr(0, colon) : spec).lexically_normal();
  if (at.run.filename().empty()) at.run = at.run.parent_path();  // "runs/x/"
  if (!with_step && !with_snapshot && !with_phi) return at;
  const std::string value = tail.substr(tail.find('=') + 1);
  if (with_phi) {
    double phi = 0;
    const auto [end, error] = std::from_chars(value.data(), value.data() + value.size(), phi);
    if (error != std::errc() || end != value.data() + value.size() || !(phi > 0 && phi < 1))
      throw BranchError("--from " + spec + ": '" + value + "' is not a volume fraction; write RUN:phi=0.66");
    at.phi = phi;
    return at;
  }
  std::int64_t number = -1;
  const auto [end, error] = std::from_chars(value.data(), value.data() + value.size(), number);
  if (error != std::errc() || end != value.data() + value.size() || number < 0)
    throw BranchError("--from " + spec + ": '" + value + "' is not a " + (with_step ? "step" : "snapshot") +
                      " number; write RUN:step=S or RUN:snapshot=K");
  (with_step ? at.step : at.snapshot) = number;
  return at;
}

std::string parent_profile_text(const BranchPoint& at) {
  const fs::path file = at.run / "profile.toml";
  if (!fs::is_directory(at.run))
    throw BranchError("--from " + at.run.string() + ": there is no such run directory");
  std::ifstream in(file);
  std::stringstream s;
  s << in.rdbuf();
  if (!in) throw BranchError("--from " + at.run.string() + ": it holds no profile.toml, so it is not a jamdem run");
  return s.str();
}

std::string inherited_profile_text(const BranchPoint& at) {
  const std::string text = parent_profile_text(at);
  toml::table t;
  try {
    t = toml::parse(text);
  } catch (const toml::parse_error&) {
    return text;  // parse_profile names the problem
  }
  if (toml::table* numerics = t["numerics"].as_table()) numerics->erase("skin");
  std::ostringstream out;
  out << t;
  return out.str();
}


std::int64_t snapshot_nearest(const fs::path& run, double phi) {
  h5::quiet();
  std::int64_t best = -1;
  double best_distance = 0, lowest = 1, highest = 0;
  for (std::int64_t k = 0; fs::exists(SnapshotWriter::file_of(run, k)); ++k) {
    double at = 0;
    try {
      h5::Handle f(h5::check(H5Fopen(SnapshotWriter::file_of(run, k).c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), "open"),
                   H5Fclose);
      at = h5::read_attribute<double>(f, "phi");
    } catch (const h5::Error& e) {
      throw BranchError("--from " + run.string() + ":phi=" + format("%g", phi) + ": snapshot " + std::to_string(k) +
                        " is unreadable (" + e.what() + ")");
    }
    lowest = std::min(lowest, at), highest = std::max(highest, at);
    if (best < 0 || std::abs(at - phi) < best_distance) best = k, best_distance = std::abs(at - phi);
  }
  constexpr double kWithin = 0.005;
  if (best < 0 || best_distance > kWithin)
    throw BranchError("--from " + run.string() + ":phi=" + format("%g", phi) + ": " +
                      (best < 0 ? std::string("it holds no snapshots")
                                : format("no snapshot lies within %g of it (they span phi %.5f to %.5f)", kWithin,
                                         lowest, highest)) +
                      "; branch from RUN:step=S, or take snapshots closer together (snapshots.every_phi)");
  return best;
}

Loaded read_branch_point(const BranchPoint& at) {
  const std::string from = "--from " + at.run.string();
  if (at.snapshot || at.phi)
    throw BranchError(from + (at.phi ? ":phi=" + format("%g", *at.phi) : ":snapshot=" + std::to_string(*at.snapshot)) +
                      " names a snapshot, and only a checkpoint holds a whole state; name RUN or RUN:step=S");
  const std::string profile_text = parent_profile_text(at);
  const std::vector<fs::path> kept = list_checkpoints(at.run);
  if (kept.empty()) throw BranchError(from + ": it holds no checkpoint to branch from");
  std::string why;
  const auto report = [&](const std::string& line) { why += "\n  " + line; };
  if (!at.step) {
    std::optional<Loaded> newest = load_newest_checkpoint(at.run, profile_text, report, [](const State&) { return ""; });
    if (!newest) throw BranchError(from + ": no intact checkpoint:" + why);
    return std::move(*newest);
  }
  std::string steps;
  for (const fs::path& file : kept) {
    try {
      State st = read_checkpoint(file, profile_text);
      if (st.step == *at.step) return {std::move(st), file};
      steps += (steps.empty() ? "" : ", ") + std::to_string(st.step);
    } catch (const CheckpointError& e) {
      report(file.filename().string() + ": " + e.what());
    }
  }
  throw BranchError(from + ": it keeps no intact checkpoint of step " + std::to_string(*at.step) +
                    " (it keeps the steps " + (steps.empty() ? "none" : steps) + ")" + why +
                    "\nbranch from one of those, or from RUN alone for its newest");
}

namespace {

std::vector<double> read_doubles(hid_t file, const char* name, std::size_t count, const std::string& source) {
  h5::Handle set(h5::check(H5Dopen2(file, name, H5P_DEFAULT), std::string(name) + " of " + source), H5Dclose);
  h5::Handle space(h5::check(H5Dget_space(set), "dataspace"), H5Sclose);
  if (static_cast<std::size_t>(H5Sget_simple_extent_npoints(space)) != count)
    throw BranchError(source + ": its " + name + " does not hold " + std::to_string(count) + " values");
  std::vector<double> v(count);
  h5::check(H5Dread(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), "read " + std::string(name));
  return v;
}

// Snapshot K of RUN as the atoms of a state (src/lammps_data.hpp).
LammpsAtoms snapshot_atoms(const BranchPoint& at, const Profile& parent, std::int64_t& step) {
  const fs::path file = SnapshotWriter::file_of(at.run, *at.snapshot);
  if (!fs::exists(file)) {
    std::int64_t count = 0;
    while (fs::exists(SnapshotWriter::file_of(at.run, count))) ++count;
    throw BranchError("--from " + at.run.string() + ": it holds no snapshot " + std::to_string(*at.snapshot) +
                      " (it holds " + (count ? "0 to " + std::to_string(count - 1) : std::string("none")) + ")");
  }
  h5::quiet();
  try {
    h5::Handle f(h5::check(H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), "open " + file.string()), H5Fclose);
    const std::size_t n = static_cast<std::size_t>(parent.scene.particles);
    LammpsAtoms atoms;
    h5::Handle box(h5::check(H5Aopen(f, "box_length", H5P_DEFAULT), "box_length"), H5Aclose);
    h5::check(H5Aread(box, H5T_NATIVE_DOUBLE, &atoms.box_length), "read box_length");
    h5::Handle st(h5::check(H5Aopen(f, "step", H5P_DEFAULT), "step"), H5Aclose);
    h5::check(H5Aread(st, H5T_NATIVE_INT64, &step), "read step");
    atoms.diameter = read_doubles(f, "diameter", n, file.string());
    atoms.density.assign(n, parent.scene.material.density);
    const std::vector<double> x = read_doubles(f, "position", 3 * n, file.string());
    const std::vector<double> v = read_doubles(f, "nonaffine_velocity", 3 * n, file.string());
    for (int a = 0; a < 3; ++a) {
      atoms.position[a].resize(n), atoms.velocity[a].resize(n), atoms.image[a].assign(n, 0);
      for (std::size_t i = 0; i < n; ++i) atoms.position[a][i] = x[3 * i + a], atoms.velocity[a][i] = v[3 * i + a];
    }
    return atoms;
  } catch (const h5::Error& e) {
    throw BranchError("--from " + at.run.string() + ": " + file.filename().string() + " is unreadable (" + e.what() + ")");
  }
}

}  // namespace

Branch load_branch(const BranchPoint& where, const Profile& child) {
  BranchPoint at = where;
  const std::string from = "--from " + at.run.string();
  const std::string text = parent_profile_text(at);
  if (at.phi) at.snapshot = snapshot_nearest(at.run, *at.phi);
  if (RunDirectory::locked(at.run))
    throw BranchError(from + ": a jamdem process is writing that run now; branch once it has stopped or finished");
  const Profile parent = parse_profile(text, (at.run / "profile.toml").string());
  if (const std::string d = profile_differences(parent.resolved, child.resolved, {"scene", "contact"}); !d.empty())
    throw BranchError(from + ": the branch's scene differs from the parent's (" + d +
                      "); a branch keeps the parent's particles, so only the rate, phi_end, time step, skin, "
                      "output, snapshot and event keys may change");
  Loaded point;
  if (at.snapshot) {
    std::int64_t step = 0;
    const LammpsAtoms atoms = snapshot_atoms(at, parent, step);
    point.file = SnapshotWriter::file_of(at.run, *at.snapshot);
    point.state = state_of(atoms, parent, point.file.string());  // done, at the snapshot's box, at rest
    point.state.step = step;
    point.state.phase_start_step = step;
  } else {
    point = read_branch_point(at);
  }
  Branch b;
  b.parent = fs::absolute(at.run).lexically_normal();
  b.checkpoint = point.file;
  if (!at.snapshot) {  // a snapshot carries neither
    const CheckpointOrigin origin = checkpoint_origin(point.file);
    b.revision = origin.revision;
    b.content_hash = origin.content_hash;
  }
  State& st = point.state;
  if (st.phase != Phase::Compression && st.phase != Phase::Done)
    throw BranchError(from + ": its checkpoint " + point.file.filename().string() + " is in the " +
                      phase_name(st.phase) + " phase; a branch starts from the compression: resume the parent "
                      "until its compression has begun (`jamdem resume " + at.run.string() + "`)");
  const double parent_dt = phase_dt(parent, st.phase);
  const double L = st.box_length(parent_dt);
  b.step = st.step;
  b.phi = solid_volume(st.particles) / (L * L * L);

  const Protocol& pr = child.protocol;
  // One leg to phi_end at a signed rate: the rate says the direction. Legs
  // take theirs from their targets (src/legs.hpp).
  const bool one_leg = !child.protocol.legs_given && !parent.protocol.legs_given;
  if (!child.protocol.legs_given && (pr.rate < 0) != (pr.phi_end > b.phi))
    throw BranchError(from + ": the branch point is at phi = " + format("%.6f", b.phi) + ", and protocol.phi_end = " +
                      format("%.6f", pr.phi_end) + " cannot be reached from there at a " +
                      (pr.rate < 0 ? "compressing" : "decompressing") + " rate; set phi_end beyond the branch point");
  b.continues_clock = one_leg && pr.driving == parent.protocol.driving && st.strain_rate == pr.rate &&
                      child.dt() == parent_dt;
  if (b.continues_clock) {
    // The parent's compression goes on: the same phase start, its end moved
    // from the parent's phi_end to the branch's (by nothing when they agree,
    // so an unchanged profile continues the parent to the bit).
    st.phase_steps += steps_between(parent.protocol.phi_end, pr.phi_end, pr.rate, child.dt());
  } else {
    st.particles.carry_velocities(parent_dt, child.dt());
    const PhasePlan first = leg_plan(child, 0, b.phi);
    st.phase_start_box = st.legs_start_box = L;
    st.phase_start_step = st.legs_start_step = st.series.next_output_step = st.step;
    st.strain_rate = first.rate;
    st.phase_steps = first.steps;
    st.leg = 0;
  }
  if (st.step >= st.phase_start_step + st.phase_steps)
    throw BranchError(from + ": the parent is already at or past " +
                      (child.protocol.legs_given ? "the first leg's target" : "protocol.phi_end = " + format("%.6f", pr.phi_end)) +
                      " at its step " + std::to_string(st.step) + " (phi = " + format("%.6f", b.phi) +
                      "); give a target beyond the branch point");
  st.phase = Phase::Compression;
  // The branch's own files start empty; what the detectors remember goes on.
  st.series.rows = 0;
  if (child.output.every_phi != parent.output.every_phi || !b.continues_clock) st.series.next_output_phi = b.phi;
  st.events.events = 0;
  st.events.current.snapshot_before = -1;  // the parent's snapshot, not the branch's
  st.snapshots.count = 0;
  b.state = std::move(st);
  return b;
}

}  // namespace jamdem
