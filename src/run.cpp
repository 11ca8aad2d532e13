#include "src/run.hpp"

#include <omp.h>

#include "revision.hpp"
#include "src/analysis.hpp"
#include "kernels/dispatch.hpp"
#include "src/checkpoint.hpp"
#include "src/driver.hpp"
#include "src/format.hpp"
#include "src/h5.hpp"
#include "src/prepare.hpp"
#include "src/run_directory.hpp"
#include "src/series_writer.hpp"

namespace jamdem {

namespace fs = std::filesystem;

namespace {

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
               {"K0", p.output.elastic_K0},
               {"rate", p.protocol.rate}};
  a.integers = {{"particles", s.particles}, {"seed", static_cast<std::int64_t>(s.seed)}};
  a.texts = {{"revision", kRevision},
             {"isa", isa_in_use()},
             {"profile", p.resolved},
             {"rate_label", p.protocol.rate_label},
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

}  // namespace


RunResult start_run(const Profile& profile, const fs::path& out, bool overwrite, const RunOptions& options) {
  RunDirectory run(out, overwrite ? RunDirectory::Mode::Overwrite : RunDirectory::Mode::Create);
  run.write_profile(profile.resolved);
  State st = prepare(profile);
  log_start(run, profile, st, "new run");
  RunResult r;
  {
    SeriesWriter series((out / "series.h5").string(), attributes(profile, st));
    Driver driver(profile, run, st, series, options);
    driver.enter(Phase::Mix);
    driver.checkpoint();  // so that a run killed at once can still be resumed
    r = driver.run();
  }
  return summarize(run, r);
}

RunResult time_compression(const Profile& profile, State st, const fs::path& out, std::int64_t steps) {
  RunDirectory run(out, RunDirectory::Mode::Overwrite);
  run.write_profile(profile.resolved);
  SeriesWriter series((out / "series.h5").string(), attributes(profile, st));
  st.series = SeriesMemory{};
  st.events = EventMemory{};
  Driver driver(profile, run, st, series);
  driver.enter({Phase::Compression, profile.protocol.rate, steps});
  return driver.run();
}

RunResult resume_run(const fs::path& out, const RunOptions& options) {
  RunDirectory run(out, RunDirectory::Mode::Resume);
  const std::string text = run.read_profile();
  const Profile profile = parse_profile(text, (out / "profile.toml").string());
  const std::string series_path = (out / "series.h5").string();
  const SeriesWriter::Counts on_disk = [&] {
    try {
      return SeriesWriter::counts_in(series_path);
    } catch (const h5::Error& e) {
      if (!restore_series_copy(out)) throw;
      run.log(std::string("resume: series.h5 is damaged (") + e.what() +
              "); restored the copy taken at the last checkpoint");
      return SeriesWriter::counts_in(series_path);
    }
  }();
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
  if (on_disk.rows > st.series.rows)
    run.log(format("resume: cutting series.h5 back from %lld to %lld rows", static_cast<long long>(on_disk.rows),
                   static_cast<long long>(st.series.rows)));
  RunResult r;
  {
    SeriesWriter series(series_path, st.series.rows, st.events.events);
    Driver driver(profile, run, st, series, options);
    r = driver.run();
  }
  return summarize(run, r);
}

}  // namespace jamdem
