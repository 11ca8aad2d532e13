#include "src/run.hpp"

#include <omp.h>

#include <cmath>
#include <iostream>
#include <optional>

#include "revision.hpp"
#include "src/analysis.hpp"
#include "kernels/dispatch.hpp"
#include "src/checkpoint.hpp"
#include "src/driver.hpp"
#include "src/format.hpp"
#include "src/h5.hpp"
#include "src/lammps_data.hpp"
#include "src/phase_plan.hpp"
#include "src/prepare.hpp"
#include "src/run_directory.hpp"
#include "src/series_writer.hpp"

namespace jamdem {

namespace fs = std::filesystem;

namespace {

// What the speed-accuracy chart says of the profile's dt.
std::string dt_accuracy(const Profile& p) {
  const double dt = p.numerics.dt_over_tc;
  if (dt <= kAccurateDtOverTc * (1 + 1e-12))
    return format("dt = t_c/%.4g is within the time steps the speed-accuracy ensembles found accurate "
                  "(up to t_c/%.4g)", 1 / dt, 1 / kAccurateDtOverTc);
  return format("warning: dt = t_c/%.4g is beyond t_c/%.4g, the largest time step at which the speed-accuracy "
                "ensembles (bench/speed-accuracy-ensemble, docs/results.md) found every observable within its noise; "
                "its results may be biased", 1 / dt, 1 / kAccurateDtOverTc);
}

SeriesAttributes attributes(const Profile& p, const State& st) {
  const Scene& s = p.scene;
  const Collision small = collision(s.material, s.d_min(), s.d_min());
  SeriesAttributes a;
  a.numbers = {{"stiffness", s.material.stiffness},
               {"viscosity", s.material.viscosity},
               {"background_viscosity", s.material.background_viscosity},
               {"mean_diameter", s.mean_diameter},
               {"density", s.material.density},
               {"size_ratio", s.size_ratio},
               {"m3", third_moment(st.particles)},
               {"contact_time", small.contact_time},
               {"restitution", small.restitution},
               {"dt", p.dt()},
               {"prepare_dt", p.prepare_dt()},
               {"K0", p.output.elastic_K0},
               {"rate", p.protocol.rate}};
  a.integers = {{"particles", s.particles},
                {"seed", static_cast<std::int64_t>(s.seed)},
                {"legs", static_cast<std::int64_t>(p.protocol.legs.size())}};
  a.texts = {{"revision", kRevision},
             {"isa", isa_in_use()},
             {"profile", p.resolved},
             {"rate_label", p.protocol.rate_label},
             {"dt_accuracy", dt_accuracy(p)},
             {"legs_description", describe_legs(p.protocol.legs)},
             {"driving", p.protocol.driving},
             {"distribution", s.distribution}};
  return a;
}

void log_start(RunDirectory& run, const Profile& profile, const State& st, const char* what) {
  const Collision small = collision(profile.scene.material, profile.scene.d_min(), profile.scene.d_min());
  run.log(format("jamdem %s, %s (%s): N = %lld, m3 = %.4f, t_c = %.6g, restitution = %.4f, dt = %.6g (t_c/%.4g), "
                 "edot_v = %.4g, %d threads",
                 kRevision, isa_in_use().c_str(), what, static_cast<long long>(profile.scene.particles), third_moment(st.particles),
                 small.contact_time, small.restitution, profile.dt(), 1 / profile.numerics.dt_over_tc,
                 profile.protocol.rate, omp_get_max_threads()));
  if (profile.numerics.dt_over_tc > kAccurateDtOverTc * (1 + 1e-12)) run.log(dt_accuracy(profile));
  if (profile.protocol.driving == "growth")
    run.log("driving: growth (a fixed box, the diameters and masses growing; the series in the co-scaled frame, "
            "README: Growth-driven compression)");
  if (profile.protocol.legs_given) run.log("the production's legs:\n" + describe_legs(profile.protocol.legs));
  if (profile.numerics.prepare_dt_over_tc != profile.numerics.dt_over_tc)
    run.log(format("the preparation runs at dt = %.6g (t_c/%.4g)", profile.prepare_dt(),
                   1 / profile.numerics.prepare_dt_over_tc));
}

// A finished campaign writes its RUN/summary.toml (what `jamdem analyze`
// writes), once series.h5 is closed. A failure there is logged, not fatal:
// the run itself is complete.
RunResult summarize(RunDirectory& run, const RunResult& r) {
  if (r.stopped_by) return r;
  try {
    analyze_run(run.path());
    run.log("summary: " + (run.path() / "summary.toml").string() + " (as `jamdem analyze` writes it)");
  } catch (const std::exception& e) {
    run.log(std::string("summary: not written (") + e.what() + "); run `jamdem analyze " + run.path().string() + "`");
  }
  return r;
}

// A new run directory's series and driver, from `st` on (entering `first`
// when given; else a branch, `new_compression` when it does not continue
// its parent's), then its summary.
RunResult drive_new(RunDirectory& run, const Profile& profile, State& st, const SeriesAttributes& attrs,
                    const RunOptions& options, std::optional<Phase> first, bool new_compression = false) {
  RunResult r;
  {
    SeriesWriter series((run.path() / "series.h5").string(), attrs);
    Driver driver(profile, run, st, series, options);
    if (first) driver.enter(*first);
    if (new_compression) driver.begin_branch_compression();
    driver.checkpoint();  // so that a run killed at once can still be resumed
    r = driver.run();
  }
  return summarize(run, r);
}

}  // namespace

RunResult start_run(const Profile& profile, const fs::path& out, bool overwrite, const RunOptions& options) {
  RunDirectory run(out, overwrite ? RunDirectory::Mode::Overwrite : RunDirectory::Mode::Create);
  run.write_profile(profile.resolved);
  State st = prepare(profile);
  log_start(run, profile, st, "new run");
  return drive_new(run, profile, st, attributes(profile, st), options, Phase::Mix);
}

RunResult start_branch(const Profile& profile, Branch from, const fs::path& out, bool overwrite,
                       const RunOptions& options) {
  std::error_code ec;
  if (fs::equivalent(out, from.parent, ec))
    throw RunDirectoryError("--out " + out.string() + " is the parent run itself; give the branch its own directory");
  RunDirectory run(out, overwrite ? RunDirectory::Mode::Overwrite : RunDirectory::Mode::Create);
  run.write_profile(profile.resolved);
  State& st = from.state;
  log_start(run, profile, st, "branch");
  const std::string origin = from.revision.empty()
                                 ? std::string("a snapshot: no revision or hash")
                                 : format("written by jamdem %s, content hash %016llx", from.revision.c_str(),
                                          static_cast<unsigned long long>(from.content_hash));
  run.log(format("branch of %s from %s: step %lld, phi = %.6f (%s); %s", from.parent.c_str(),
                 from.checkpoint.filename().c_str(), static_cast<long long>(from.step), from.phi, origin.c_str(),
                 from.continues_clock ? "the parent's compression goes on" : "a new compression from there"));
  SeriesAttributes a = attributes(profile, st);
  a.texts["branch_of"] = from.parent.string();
  a.texts["branch_checkpoint"] = from.checkpoint.filename().string();
  a.texts["branch_revision"] = from.revision;
  a.integers["branch_step"] = from.step;
  a.integers["branch_content_hash"] = from.content_hash;
  a.numbers["branch_phi"] = from.phi;
  return drive_new(run, profile, st, a, options, std::nullopt, !from.continues_clock);
}

void export_lammps(const BranchPoint& at, const fs::path& data) {
  // A run directory, or a checkpoint file of its own (a bench state).
  const Loaded point = fs::is_regular_file(at.run) && !at.step
                           ? Loaded{read_checkpoint(at.run, checkpoint_profile(at.run)), at.run}
                           : read_branch_point(at);
  const Profile p = parse_profile(checkpoint_profile(point.file), point.file.string());
  const double dt = phase_dt(p, point.state.phase);
  write_lammps_data(data, point.state, point.state.box_length(dt), dt, p.scene.material.density,
                    format("jamdem %s: %s, step %lld", kRevision, point.file.c_str(),
                           static_cast<long long>(point.state.step)));
  std::cerr << "wrote " << data.string() << " (" << point.state.particles.size() << " atoms, step "
            << point.state.step << " of " << at.run.string() << ")\n";
}

void import_lammps(const fs::path& data, const std::string& profile_path, const std::vector<std::string>& overrides,
                   const fs::path& out) {
  const LammpsAtoms atoms = read_lammps_data(data);
  const Profile profile = profile_path.empty()
                              ? parse_profile(profile_for(atoms), data.string() + " (its N, density and diameters)", overrides)
                              : load_profile(profile_path, overrides);
  const State st = state_of(atoms, profile, data.string());
  RunDirectory run(out, RunDirectory::Mode::Create);
  run.write_profile(profile.resolved);
  write_checkpoint(out, st, profile.resolved);
  run.log(format("imported %zu atoms from %s: L = %.17g, phi = %.6f; start runs from it with `jamdem run --from %s`",
                 st.particles.size(), data.c_str(), atoms.box_length,
                 solid_volume(st.particles) / std::pow(atoms.box_length, 3), out.c_str()));
}

RunResult time_compression(const Profile& profile, State st, const fs::path& out, std::int64_t steps,
                           const RunOptions& options) {
  RunDirectory run(out, RunDirectory::Mode::Overwrite);
  run.write_profile(profile.resolved);
  SeriesWriter series((out / "series.h5").string(), attributes(profile, st));
  st.series = SeriesMemory{};
  st.events = EventMemory{};
  Driver driver(profile, run, st, series, options);
  driver.enter({Phase::Compression, profile.protocol.rate, steps});
  return driver.run();
}

RunResult resume_run(const fs::path& out, const RunOptions& options, std::optional<double> skin) {
  if (skin && !(*skin > 0 && *skin < 1))
    throw ProfileError("--skin " + format("%g", *skin) + ": the neighbour skin must lie between 0 and 1 (units of <d>)");
  RunDirectory run(out, RunDirectory::Mode::Resume);
  const std::string text = run.read_profile();
  Profile profile = parse_profile(text, (out / "profile.toml").string());
  // The run's profile is the text it recorded: its checkpoints are bound to
  // that text, and a key added to jamdem since (parsed at its default)
  // must not make them another profile's.
  profile.resolved = text;
  const std::string series_path = (out / "series.h5").string();
  if (!fs::exists(series_path) && !fs::exists(out / "series-at-checkpoint.h5") && list_checkpoints(out).empty())
    throw RunDirectoryError("'" + out.string() + "' holds no checkpoint and no series.h5: the run was stopped before "
                            "its first checkpoint, so there is nothing to resume; start it again with `jamdem run "
                            "--overwrite`");
  if (!fs::exists(series_path) && !fs::exists(out / "series-at-checkpoint.h5"))
    throw RunDirectoryError("'" + out.string() + "' holds checkpoints but no series.h5 (nor its copy): a state as "
                            "`jamdem import` writes one, or a run whose series was deleted; start a run from it with "
                            "`jamdem run --from " + out.string() + "`, or the run again with `jamdem run --overwrite`");
  // `use` of series.h5, done again on the copy taken at the last checkpoint
  // when the file is damaged: it cannot be read, or (a kill in the middle of
  // a flush, met in a loaded clean-clone CI run) it reads but cannot be cut back.
  const auto on_series_or_its_copy = [&](const auto& use) {
    try {
      return use();
    } catch (const h5::Error& e) {
      if (!restore_series_copy(out)) throw;
      run.log(std::string("resume: series.h5 is damaged (") + e.what() +
              "); restored the copy taken at the last checkpoint");
      return use();
    }
  };
  const SeriesWriter::Counts on_disk = on_series_or_its_copy([&] { return SeriesWriter::counts_in(series_path); });
  auto loaded = load_newest_checkpoint(
      out, profile.resolved, [&](const std::string& why) { run.log("resume: " + why); },
      [&](const State& st) {
        return st.series.rows <= on_disk.rows && st.events.events <= on_disk.events
                   ? std::string()
                   : format("it counts %lld rows and %lld events but series.h5 holds %lld and %lld",
                            static_cast<long long>(st.series.rows), static_cast<long long>(st.events.events),
                            static_cast<long long>(on_disk.rows), static_cast<long long>(on_disk.events));
      });
  if (!loaded)
    throw CheckpointError("no intact checkpoint to resume from in '" + out.string() +
                          "' (nothing was deleted); start again with `jamdem run --overwrite`");
  State& st = loaded->state;
  if (st.phase == Phase::Done) {
    run.log("resume: " + out.string() + " is already complete (" + loaded->file.filename().string() + ")");
    return {};
  }
  log_start(run, profile, st, ("resume from " + loaded->file.filename().string()).c_str());
  if (skin && *skin != profile.numerics.skin) {
    run.log(format("resume: neighbour skin %g <d> for this sitting, the profile's %g (no result depends on it)", *skin,
                   profile.numerics.skin));
    profile.numerics.skin = *skin;
  }
  if (on_disk.rows > st.series.rows)
    run.log(format("resume: cutting series.h5 back from %lld to %lld rows", static_cast<long long>(on_disk.rows),
                   static_cast<long long>(st.series.rows)));
  RunResult r;
  {
    std::optional<SeriesWriter> series;
    on_series_or_its_copy([&] { series.emplace(series_path, st.series.rows, st.events.events); });
    Driver driver(profile, run, st, *series, options);
    r = driver.run();
  }
  return summarize(run, r);
}

}  // namespace jamdem
