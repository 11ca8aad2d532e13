#include "src/campaign.hpp"

#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "revision.hpp"
#include "src/build_isa.hpp"
#include "src/analysis.hpp"
#include "src/checkpoint.hpp"
#include "src/engine.hpp"
#include "src/events.hpp"
#include "src/observables.hpp"
#include "src/prepare.hpp"
#include "src/run_directory.hpp"
#include "src/series_writer.hpp"
#include "src/signals.hpp"
#include "src/snapshots.hpp"
#include "src/status.hpp"
#include "src/thread_tuner.hpp"

namespace jamdem {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

std::string format(const char* fmt, auto... args) {
  char buf[512];
  std::snprintf(buf, sizeof buf, fmt, args...);
  return buf;
}

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// Steps to strain a box at volumetric rate edot_v from phi0 to phi1
// (V ~ 1/phi, so edot_v t = -ln(phi1/phi0)).
std::int64_t steps_between(double phi0, double phi1, double rate, double dt) {
  return static_cast<std::int64_t>(std::ceil(-std::log(phi1 / phi0) / (rate * dt)));
}

struct PhasePlan {
  Phase phase;
  double rate;
  std::int64_t steps;
};

// The protocol's phases, indexed by Phase.
std::vector<PhasePlan> plan(const Profile& p) {
  const Protocol& pr = p.protocol;
  const double dt = p.dt(), tc = p.contact_time();
  return {
      {Phase::Mix, 0.0, static_cast<std::int64_t>(std::ceil(pr.mix_time * tc / dt))},
      {Phase::FastCompression, pr.prepare_rate, steps_between(pr.phi_prepare, pr.phi_start, pr.prepare_rate, dt)},
      {Phase::Relax, 0.0, static_cast<std::int64_t>(std::ceil(pr.relax_time * tc / dt))},
      {Phase::Compression, pr.rate, steps_between(pr.phi_start, pr.phi_end, pr.rate, dt)},
  };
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
               {"K0", p.output.elastic_K0},
               {"rate", p.protocol.rate}};
  a.integers = {{"particles", s.particles}, {"seed", static_cast<std::int64_t>(s.seed)}};
  a.texts = {{"revision", kRevision},
             {"isa", build_isa()},
             {"profile", p.resolved},
             {"rate_label", p.protocol.rate_label},
             {"distribution", s.distribution}};
  return a;
}

// Advances a State through the rest of the protocol.
class Driver {
 public:
  Driver(const Profile& profile, RunDirectory& run, State& st, SeriesWriter& series, const RunOptions& options = {})
      : profile_(profile), run_(run), st_(st), series_(series), engine_(profile, st), phases_(plan(profile)),
        snapshots_(run.path(), st.snapshots.count), dt_(profile.dt()), solid_(solid_volume(st.particles)),
        adapt_threads_(options.adapt_threads), tuner_(omp_get_max_threads()) {
    for (const PhasePlan& ph : phases_) total_steps_ += ph.steps;
  }

  void enter(Phase phase) { enter(phases_[static_cast<std::size_t>(phase)]); }
  void enter(const PhasePlan& ph) {
    const Phase phase = ph.phase;
    st_.phase_start_box = st_.box_length(dt_);
    st_.phase_start_step = st_.step;
    st_.phase = ph.phase;
    st_.strain_rate = ph.rate;
    st_.phase_steps = ph.steps;
    if (phase == Phase::Compression) {
      st_.series.next_output_phi = next_level(profile_.protocol.phi_start, profile_.output.every_phi);
      st_.snapshots.next_phi = profile_.protocol.phi_start;
      st_.snapshots.previous_step = st_.step;
      const Frame start = frame_of(st_.particles, nullptr);
      for (int a = 0; a < 3; ++a) st_.snapshots.reference[a] = start.position[a];
    }
    run_.log(format("phase %s: %lld steps from phi = %.4f", phase_name(phase), static_cast<long long>(ph.steps), phi()));
  }

  void checkpoint() {
    series_.flush(true);  // the series holds every row the checkpoint counts, on disk
    write_checkpoint(run_.path(), st_, profile_.resolved);
    last_checkpoint_step_ = st_.step;
    last_checkpoint_ = Clock::now();
  }

  CampaignResult run() {
    install_stop_handlers();
    const auto start = Clock::now();
    const std::int64_t first_step = st_.step;
    last_checkpoint_ = last_flush_ = last_progress_ = start;
    steps_at_progress_ = first_step;
    CampaignResult r;
    while (st_.phase != Phase::Done) {
      while (!st_.phase_done()) {
        advance();
        if ((r.stopped_by = stop_requested())) break;
      }
      if (r.stopped_by) break;
      if (st_.phase == Phase::Compression)
        st_.phase = Phase::Done;
      else
        enter(static_cast<Phase>(static_cast<int>(st_.phase) + 1));
    }
    checkpoint();
    r.steps = st_.step - first_step;
    r.rows = series_.rows();
    r.rebuilds = engine_.neighbours().builds;
    r.list_entries_per_particle =
        static_cast<double>(engine_.neighbours().entries()) / static_cast<double>(st_.particles.size());
    r.wall_seconds = seconds_since(start);
    r.particle_steps_per_second =
        static_cast<double>(r.steps) * static_cast<double>(profile_.scene.particles) / r.wall_seconds;
    if (r.stopped_by)
      run_.log(format("stopped by %s at step %lld with a checkpoint; continue with: jamdem resume %s",
                      signal_name(r.stopped_by), static_cast<long long>(st_.step), run_.path().c_str()));
    else
      run_.log(format("done: %lld steps, %lld rows in %s, %.3g particle-steps/s, %lld neighbour rebuilds",
                      static_cast<long long>(st_.step), static_cast<long long>(r.rows), format_duration(r.wall_seconds).c_str(),
                      r.particle_steps_per_second, static_cast<long long>(engine_.neighbours().builds)));
    progress(true);
    return r;
  }

 private:
  double phi_at(std::int64_t step) const { return solid_ / std::pow(st_.box_length_at(step, dt_), 3); }
  double phi() const { return phi_at(st_.step); }
  // +1 where the compression raises phi, -1 where a decompression lowers it.
  double phi_direction() const { return profile_.protocol.rate < 0 ? 1 : -1; }

  // Is a series row due at `step` of the compression phase?
  bool output_due(std::int64_t step) const {
    if (st_.phase != Phase::Compression) return false;
    const std::int64_t in_phase = step - st_.phase_start_step;
    if (in_phase == 0 || in_phase == st_.phase_steps - 1) return true;
    return phi_direction() * (phi_at(step) - st_.series.next_output_phi) >= 0;
  }

  // The first multiple of `every` from phi_start beyond `phi`, in the
  // direction of the compression (or decompression).
  double next_level(double phi, double every) const {
    const double sign = phi_direction();
    const double levels = std::floor(sign * (phi - profile_.protocol.phi_start) / every + 1e-9) + 1;
    return profile_.protocol.phi_start + sign * every * levels;
  }

  // The snapshots due at this row (src/snapshots.hpp); sets the event's
  // snapshot indices.
  void take_snapshots(const Frame& frame, Detection& d) {
    const SnapshotSchedule& when = profile_.snapshots;
    SnapshotMemory& m = st_.snapshots;
    const SnapshotRow row{last_.step, last_.time, last_.phi, last_.box_length, last_.pressure, &frame};
    const auto taken_at = [&](std::int64_t step) { return m.count > 0 && m.previous_step == step; };
    if (when.events && d.started) {
      Event& e = st_.events.current;
      const SnapshotRow before{e.start_step, static_cast<double>(e.start_step) * dt_, e.phi_start,
                               st_.box_length_at(e.start_step, dt_), e.pressure_before, &st_.events.reference};
      e.snapshot_before = taken_at(e.start_step)
                              ? m.count - 1
                              : snapshots_.write(m, before, st_.particles, "before_event", st_.events.events);
    }
    if (when.events && d.ended)
      d.ended->snapshot_after = snapshots_.write(m, row, st_.particles, "after_event", st_.events.events - 1);
    if (when.every_phi > 0 && !st_.events.active && (m.count == 0 || phi_direction() * (row.phi - m.next_phi) >= 0)) {
      if (!taken_at(row.step)) snapshots_.write(m, row, st_.particles, "phi", -1);
      m.next_phi = next_level(row.phi, when.every_phi);
    }
  }

  // Steps at most this many at a time between looks at the clock and signals.
  static constexpr std::int64_t kBlock = 500;

  // One block of steps: up to the next output step (which it measures), the
  // next step-count checkpoint, the end of the phase, or kBlock steps.
  void advance() {
    const Output& o = profile_.output;
    std::int64_t limit = std::min(st_.phase_start_step + st_.phase_steps, st_.step + kBlock);
    if (o.checkpoint_every_steps > 0)
      limit = std::min(limit, (st_.step / o.checkpoint_every_steps + 1) * o.checkpoint_every_steps);
    std::int64_t last = st_.step;
    while (last < limit && !output_due(last)) ++last;
    const bool measure = last < limit;
    const auto block_start = Clock::now();
    const std::int64_t block_steps = measure ? last - st_.step + 1 : limit - st_.step;
    // Overlaps are checked in every phase, not only on rows (mix, fast
    // compression and relax have none): the block that passes a multiple of
    // kOverlapCheck steps measures its last step for it. A measured step
    // costs about six plain ones (N = 1000, one thread): measuring every
    // block cost 1.5% of the stepping (measured), one in ten about 0.15%.
    constexpr std::int64_t kOverlapCheck = 10 * kBlock;
    const bool check = measure || (st_.step + block_steps) / kOverlapCheck != st_.step / kOverlapCheck;
    engine_.run(block_steps, check);
    if (check) engine_.check_overlaps(0.5);
    if (adapt_threads_) adapt_threads(block_steps, seconds_since(block_start));
    try {
      if (measure) {
        last_ = observe(profile_, engine_, st_.series);
        series_.append(last_);
        st_.series.rows = series_.rows();
        st_.series.next_output_phi = next_level(last_.phi, o.every_phi);
        const Frame frame = frame_of(st_.particles, &engine_.velocities());
        const bool last_row = last_.step == st_.phase_start_step + st_.phase_steps - 1;
        Detection d = detect_event(st_.events, profile_.events, last_, frame, profile_.scene.mean_diameter, last_row);
        take_snapshots(frame, d);
        if (const std::optional<Event>& event = d.ended) {
          series_.append(*event);
          run_.log(format("event %lld: phi %.5f -> %.5f, peak K %.3g, p %.4g -> %.4g, %lld particles (%.1f%%)%s",
                          static_cast<long long>(st_.events.events), event->phi_start, event->phi_end,
                          event->peak_energy_ratio, event->pressure_before, event->pressure_after,
                          static_cast<long long>(event->participants), 100 * event->participant_fraction,
                          event->truncated ? ", truncated by the end of the compression" : ""));
        }
      }
      if (seconds_since(last_flush_) >= o.flush_every_s) {
        series_.flush();
        last_flush_ = Clock::now();
      }
    } catch (const h5::Error& e) {
      throw h5::Error(std::string(e.what()) + ": could not write the run's output (is the disk full or read-only?). "
                      "The last checkpoint and the output up to it are intact: make room, then `jamdem resume " +
                      run_.path().string() + "`");
    }
    if ((o.checkpoint_every_s > 0 && seconds_since(last_checkpoint_) >= o.checkpoint_every_s) ||
        (o.checkpoint_every_steps > 0 && st_.step % o.checkpoint_every_steps == 0))
      checkpoint();
    if (seconds_since(last_progress_) >= o.progress_every_s) progress(false);
  }

  // Windows of at least a second of stepping feed the thread tuner.
  void adapt_threads(std::int64_t steps, double seconds) {
    window_steps_ += steps;
    window_seconds_ += seconds;
    if (window_seconds_ < 1.0) return;
    const int before = tuner_.threads();
    const int after = tuner_.update(static_cast<double>(window_steps_) / window_seconds_);
    if (after != before) omp_set_num_threads(after);
    window_steps_ = 0;
    window_seconds_ = 0;
  }

  void progress(bool final) {
    const double since = seconds_since(last_progress_);
    const double steps_per_s = since > 0 ? static_cast<double>(st_.step - steps_at_progress_) / since : 0;
    RunStatus s;
    s.phase = phase_name(st_.phase);
    s.step = st_.step;
    s.total_steps = total_steps_;
    s.phi = phi();
    s.pressure = last_.pressure;
    s.energy_ratio = last_.energy_ratio;
    s.particle_steps_per_second = steps_per_s * static_cast<double>(profile_.scene.particles);
    s.eta_seconds = steps_per_s > 0 ? static_cast<double>(total_steps_ - st_.step) / steps_per_s : 0;
    s.last_checkpoint_step = last_checkpoint_step_;
    s.pid = ::getpid();
    s.updated = std::chrono::duration_cast<std::chrono::seconds>(std::chrono::system_clock::now().time_since_epoch()).count();
    write_status(run_.path(), s);
    if (!final)
      run_.log(format("[%s] step %lld  phi %.5f  p %.4g  K %.3g  %.3g particle-steps/s on %d threads  %.1f%%  ETA %s",
                      s.phase.c_str(), static_cast<long long>(s.step), s.phi, s.pressure, s.energy_ratio,
                      s.particle_steps_per_second, omp_get_max_threads(),
                      100.0 * static_cast<double>(s.step) / static_cast<double>(total_steps_),
                      format_duration(s.eta_seconds).c_str()));
    last_progress_ = Clock::now();
    steps_at_progress_ = st_.step;
  }

  const Profile& profile_;
  RunDirectory& run_;
  State& st_;
  SeriesWriter& series_;
  Engine engine_;
  std::vector<PhasePlan> phases_;
  SnapshotWriter snapshots_;
  double dt_, solid_;
  std::int64_t total_steps_ = 0;
  Sample last_{};
  bool adapt_threads_;
  ThreadTuner tuner_;
  std::int64_t window_steps_ = 0;
  double window_seconds_ = 0;
  Clock::time_point last_checkpoint_, last_flush_, last_progress_;
  std::int64_t steps_at_progress_ = 0, last_checkpoint_step_ = -1;
};

void log_start(RunDirectory& run, const Profile& profile, const State& st, const char* what) {
  const Collision small = collision(profile.scene.material, profile.scene.d_min(), profile.scene.d_min());
  run.log(format("jamdem %s, %s (%s): N = %lld, m3 = %.4f, t_c = %.6g, restitution = %.4f, dt = %.6g (t_c/%.4g), "
                 "edot_v = %.4g, %d threads",
                 kRevision, build_isa(), what, static_cast<long long>(profile.scene.particles), third_moment(st.particles),
                 small.contact_time, small.restitution, profile.dt(), 1 / profile.numerics.dt_over_tc,
                 profile.protocol.rate, omp_get_max_threads()));
}

// A finished campaign writes its RUN/summary.toml (what `jamdem analyze`
// writes), once series.h5 is closed. A failure there is logged, not fatal:
// the run itself is complete.
CampaignResult summarize(RunDirectory& run, const CampaignResult& r) {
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

std::int64_t protocol_steps(const Profile& profile) {
  std::int64_t steps = 0;
  for (const PhasePlan& ph : plan(profile)) steps += ph.steps;
  return steps;
}

CampaignResult run_campaign(const Profile& profile, const fs::path& out, bool overwrite, const RunOptions& options) {
  RunDirectory run(out, overwrite ? RunDirectory::Mode::Overwrite : RunDirectory::Mode::Create);
  run.write_profile(profile.resolved);
  State st = prepare(profile);
  log_start(run, profile, st, "new run");
  CampaignResult r;
  {
    SeriesWriter series((out / "series.h5").string(), attributes(profile, st));
    Driver driver(profile, run, st, series, options);
    driver.enter(Phase::Mix);
    driver.checkpoint();  // so that a run killed at once can still be resumed
    r = driver.run();
  }
  return summarize(run, r);
}

CampaignResult time_compression(const Profile& profile, State st, const fs::path& out, std::int64_t steps) {
  RunDirectory run(out, RunDirectory::Mode::Overwrite);
  run.write_profile(profile.resolved);
  SeriesWriter series((out / "series.h5").string(), attributes(profile, st));
  st.series = SeriesMemory{};
  st.events = EventMemory{};
  Driver driver(profile, run, st, series);
  driver.enter({Phase::Compression, profile.protocol.rate, steps});
  return driver.run();
}

CampaignResult resume_campaign(const fs::path& out, const RunOptions& options) {
  RunDirectory run(out, RunDirectory::Mode::Resume);
  const std::string text = run.read_profile();
  const Profile profile = parse_profile(text, (out / "profile.toml").string());
  const std::string series_path = (out / "series.h5").string();
  const SeriesWriter::Counts on_disk = SeriesWriter::counts_in(series_path);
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
  CampaignResult r;
  {
    SeriesWriter series(series_path, st.series.rows, st.events.events);
    Driver driver(profile, run, st, series, options);
    r = driver.run();
  }
  return summarize(run, r);
}

}  // namespace jamdem
