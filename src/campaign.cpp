#include "src/campaign.hpp"

#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>

#include "revision.hpp"
#include "src/engine.hpp"
#include "src/observables.hpp"
#include "src/prepare.hpp"
#include "src/run_directory.hpp"
#include "src/series_writer.hpp"

namespace jamdem {

namespace {

using Clock = std::chrono::steady_clock;

std::string format(const char* fmt, auto... args) {
  char buf[512];
  std::snprintf(buf, sizeof buf, fmt, args...);
  return buf;
}

std::string duration(double s) {
  if (!std::isfinite(s)) return "?";
  if (s < 120) return format("%.0fs", s);
  if (s < 7200) return format("%.0fm%02.0fs", std::floor(s / 60), std::fmod(s, 60));
  return format("%.0fh%02.0fm", std::floor(s / 3600), std::floor(std::fmod(s, 3600) / 60));
}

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

void begin_phase(State& st, const PhasePlan& ph, double dt) {
  st.phase_start_box = st.box_length(dt);
  st.phase_start_step = st.step;
  st.phase = ph.phase;
  st.strain_rate = ph.rate;
  st.phase_steps = ph.steps;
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
             {"profile", p.resolved},
             {"rate_label", p.protocol.rate_label},
             {"distribution", s.distribution}};
  return a;
}

// Is a series row due at the current step of the compression phase?
bool output_due(const Profile& p, const State& st, double solid, double dt) {
  const std::int64_t in_phase = st.step - st.phase_start_step;
  if (in_phase == 0 || in_phase == st.phase_steps - 1) return true;
  const double L = st.box_length(dt);
  const double phi = solid / (L * L * L);
  const double sign = p.protocol.rate < 0 ? 1 : -1;
  return sign * (phi - st.series.next_output_phi) >= 0;
}

void schedule_next_output(const Profile& p, State& st, double phi) {
  const double sign = p.protocol.rate < 0 ? 1 : -1, every = p.output.every_phi;
  const double levels = std::floor(sign * (phi - p.protocol.phi_start) / every + 1e-9) + 1;
  st.series.next_output_phi = p.protocol.phi_start + sign * every * levels;
}

}  // namespace

CampaignResult run_campaign(const Profile& profile, const std::filesystem::path& out, bool overwrite) {
  RunDirectory run(out, overwrite);
  run.write_profile(profile.resolved);
  State st = prepare(profile);
  Engine engine(profile, st);
  const double dt = profile.dt(), solid = solid_volume(st.particles);
  const Collision small = collision(profile.scene.material, profile.scene.d_min(), profile.scene.d_min());
  run.log(format("jamdem %s: N = %lld, m3 = %.4f, t_c = %.6g, restitution = %.4f, dt = %.6g (t_c/%.4g), "
                 "edot_v = %.4g, %d threads",
                 kRevision, static_cast<long long>(profile.scene.particles), third_moment(st.particles),
                 small.contact_time, small.restitution, dt, 1 / profile.numerics.dt_over_tc, profile.protocol.rate,
                 omp_get_max_threads()));

  SeriesWriter series((out / "series.h5").string(), attributes(profile, st));
  const std::vector<PhasePlan> phases = plan(profile);
  std::int64_t total_steps = 0;
  for (const PhasePlan& ph : phases) total_steps += ph.steps;

  const auto start = Clock::now();
  auto last_progress = start, last_flush = start;
  std::int64_t steps_at_last_progress = 0;
  Sample last{};
  for (const PhasePlan& ph : phases) {
    begin_phase(st, ph, dt);
    run.log(format("phase %s: %lld steps from phi = %.4f", phase_name(ph.phase), static_cast<long long>(ph.steps),
                   solid / std::pow(st.box_length(dt), 3)));
    if (ph.phase == Phase::Compression) schedule_next_output(profile, st, profile.protocol.phi_start);
    while (!st.phase_done()) {
      const bool measure = ph.phase == Phase::Compression && output_due(profile, st, solid, dt);
      engine.advance(measure);
      if (measure) {
        last = observe(profile, engine, st.series);
        series.append(last);
        st.series.rows = series.rows();
        schedule_next_output(profile, st, last.phi);
      }
      const auto now = Clock::now();
      if (std::chrono::duration<double>(now - last_flush).count() >= profile.output.flush_every_s) {
        series.flush();
        last_flush = now;
      }
      const double since = std::chrono::duration<double>(now - last_progress).count();
      if (since >= profile.output.progress_every_s) {
        const double rate = static_cast<double>(st.step - steps_at_last_progress) / since;
        const double L = st.box_length(dt);
        run.log(format("[%s] step %lld  phi %.5f  p %.4g  K %.3g  %.3g particle-steps/s  %.1f%%  ETA %s",
                       phase_name(st.phase), static_cast<long long>(st.step), solid / (L * L * L), last.pressure,
                       last.energy_ratio, rate * static_cast<double>(profile.scene.particles),
                       100.0 * static_cast<double>(st.step) / static_cast<double>(total_steps),
                       duration(static_cast<double>(total_steps - st.step) / rate).c_str()));
        last_progress = now;
        steps_at_last_progress = st.step;
      }
    }
  }
  st.phase = Phase::Done;
  series.flush();

  CampaignResult r;
  r.steps = st.step;
  r.rows = series.rows();
  r.wall_seconds = std::chrono::duration<double>(Clock::now() - start).count();
  r.particle_steps_per_second = static_cast<double>(st.step) * static_cast<double>(profile.scene.particles) / r.wall_seconds;
  run.log(format("done: %lld steps, %lld rows in %s, %.3g particle-steps/s, %lld neighbour rebuilds",
                 static_cast<long long>(r.steps), static_cast<long long>(r.rows), duration(r.wall_seconds).c_str(),
                 r.particle_steps_per_second, static_cast<long long>(engine.neighbours().builds)));
  return r;
}

}  // namespace jamdem
