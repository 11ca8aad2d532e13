#include "src/bench.hpp"

#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <iostream>

#include "kernels/dispatch.hpp"
#include "src/checkpoint.hpp"
#include "src/format.hpp"
#include "src/prepare.hpp"
#include "src/run.hpp"

namespace jamdem {

namespace fs = std::filesystem;

namespace {

const fs::path kCache = fs::temp_directory_path() / "jamdem-bench";

// `state_file` if it holds an intact state (a cache from an older jamdem
// is removed), else what `make` writes to it; then velocities scaled to the
// profile's dt, the phase restarting at the state's box and step.
State cached_state(const Profile& profile, const fs::path& state_file, bool is_cache,
                   const std::function<fs::path(const fs::path& run)>& make) {
  if (fs::exists(state_file) && is_cache) {
    try {
      (void)read_checkpoint(state_file, checkpoint_profile(state_file));
    } catch (const CheckpointError&) {
      fs::remove(state_file);
    }
  }
  if (!fs::exists(state_file)) {
    std::cerr << "bench: preparing the state (once; cached in " << state_file << ")\n";
    const fs::path run = kCache / ("prepare-" + state_file.stem().string());
    const fs::path made = make(run);
    fs::create_directories(state_file.parent_path());
    fs::copy_file(made, state_file, fs::copy_options::overwrite_existing);
    fs::remove_all(run);
  }
  const std::string stored = checkpoint_profile(state_file);
  State prepared = read_checkpoint(state_file, stored);
  const double stored_dt = parse_profile(stored, state_file.string()).dt();
  prepared.particles.carry_velocities(stored_dt, profile.dt());
  // Keep the state's time and box: the phase restarts at its current L.
  prepared.phase_start_box = prepared.box_length(stored_dt);
  prepared.phase_start_step = prepared.legs_start_step = prepared.step;
  prepared.legs_start_box = prepared.phase_start_box;
  prepared.strain_rate = 0;
  return prepared;
}

// The last repetition's passes, in ms per 1000 steps, a thread a row.
void print_phases(const RunResult& r, std::int64_t steps) {
  const double per = 1e6 / static_cast<double>(steps);  // s -> ms per 1000 steps
  std::printf("phases of the last repetition, ms per 1000 steps:\n");
  std::printf("  thread  neighbours    forces  integration   waiting     total\n");
  for (std::size_t t = 0; t < r.passes.size(); ++t) {
    const PassSeconds& p = r.passes[t];
    std::printf("  %6zu  %10.2f  %8.2f  %11.2f  %8.2f  %8.2f\n", t, p.neighbours * per, p.forces * per,
                p.integration * per, p.waiting * per, p.total() * per);
  }
  std::printf("  driver: output (rows, events, snapshots, flushes) %.2f, checkpoints %.2f; the run's wall %.2f\n",
              r.output_seconds * per, r.checkpoint_seconds * per, r.wall_seconds * per);
}

}  // namespace

State prepared_state(const Profile& profile, double phi_target, const fs::path& state) {
  // The preparation: the profile's protocol, ending at phi_target at rate S
  // or the profile's rate, whichever is faster.
  const double rate_S = rate_from_label("S", time_unit(profile.scene.material, profile.scene.mean_diameter));
  char phi[32], rate[32];
  std::snprintf(phi, sizeof phi, "%.17g", phi_target);
  std::snprintf(rate, sizeof rate, "%.17g", std::min(rate_S, profile.protocol.rate));
  const Profile prepare = parse_profile(profile.resolved, profile.source,
                                        {std::string("protocol.phi_end=") + phi, std::string("protocol.rate=") + rate,
                                         "output.every_phi=1e-2", "output.checkpoint_every_s=0"});
  const std::size_t key = std::hash<std::string>{}(prepare.resolved);
  return cached_state(profile, state.empty() ? kCache / ("state-" + std::to_string(key) + ".h5") : state,
                      state.empty(), [&](const fs::path& run) {
                        start_run(prepare, run, true);
                        return list_checkpoints(run).front();
                      });
}

State campaign_state(const Profile& profile, double phi, std::int64_t warmup, const fs::path& state) {
  // The prepared state, then `warmup` steps at the profile's own rate.
  const State prepared = prepared_state(profile, phi);
  const std::size_t key = std::hash<std::string>{}(profile.resolved + format("%.17g %lld", phi, static_cast<long long>(warmup)));
  return cached_state(profile, state.empty() ? kCache / ("campaign-" + std::to_string(key) + ".h5") : state,
                      state.empty(), [&](const fs::path& run) {
                        time_compression(profile, prepared, run, warmup);
                        return list_checkpoints(run).front();
                      });
}

double run_bench(const Profile& profile, const BenchOptions& o) {
  if (profile.protocol.legs_given)
    throw ProfileError(profile.source + ": jamdem bench times one compression at protocol.rate; give it a profile "
                       "without [[protocol.legs]] (the cycle's scene with phi_end and rate)");
  if (profile.protocol.quasistatic())
    throw ProfileError(profile.source + ": jamdem bench times the dynamics; a quasi-static run's cost is in its series "
                       "(minimisation_iterations) and bench/aqs-vs-rates compares it with the rates'");
  const State prepared = o.campaign ? campaign_state(profile, o.phi, o.campaign_warmup, o.state)
                                    : prepared_state(profile, o.phi, o.state);
  const double phi = solid_volume(prepared.particles) / std::pow(prepared.box_length(profile.dt()), 3);
  const fs::path cache = fs::temp_directory_path() / "jamdem-bench";
  std::vector<double> rates, whole_rates;  // the steps', and the run's (setup and closing checkpoint included)
  RunResult res;
  for (int r = 0; r < o.repeat; ++r) {
    const fs::path run = cache / ("timed-" + std::to_string(::getpid()));
    RunOptions options;
    options.time_passes = o.phases;
    res = time_compression(profile, prepared, run, o.steps, options);
    if (!o.keep.empty() && r == o.repeat - 1) {
      fs::remove_all(o.keep);
      fs::rename(run, o.keep);
    }
    fs::remove_all(run);
    const double steps_seconds = res.wall_seconds - res.setup_seconds - res.closing_checkpoint_seconds;
    rates.push_back(static_cast<double>(res.steps) * static_cast<double>(profile.scene.particles) / steps_seconds);
    whole_rates.push_back(res.particle_steps_per_second);
    std::printf("repetition %d: %.4g particle-steps/s (setup %.1f ms, closing checkpoint %.1f ms, with them %.4g)\n",
                r + 1, rates.back(), 1e3 * res.setup_seconds, 1e3 * res.closing_checkpoint_seconds, whole_rates.back());
  }
  const auto median_of = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  const double median = median_of(rates);
  const int threads = omp_get_max_threads();
  const double N = static_cast<double>(profile.scene.particles);
  // XXXS, phi 0.60 -> 0.70 at this dt: steps = ln(0.7/0.6) / (|edot_v| dt).
  const double tu = time_unit(profile.scene.material, profile.scene.mean_diameter);
  const double xxxs_steps = std::log(0.70 / 0.60) / (-rate_from_label("XXXS", tu) * profile.dt());
  std::printf("N = %.0f, phi = %.4f%s, %d threads, %lld steps x %d\n", N, phi,
              o.campaign ? format(" (prepared, then %lld steps at the campaign's rate)",
                                  static_cast<long long>(o.campaign_warmup)).c_str()
                         : "",
              threads, static_cast<long long>(o.steps), o.repeat);
  std::printf("kernels: %s\n", isa_in_use().c_str());
  const auto per_1000_steps = [&](std::int64_t n) { return 1000.0 * static_cast<double>(n) / static_cast<double>(o.steps); };
  std::printf("neighbour-list entries per particle: %.2f, rebuilds per 1000 steps: %.2f\n",
              res.list_entries_per_particle, per_1000_steps(res.rebuilds));
  std::printf("near rows (src/skin_rule.hpp): %.2f entries per particle at the end (padding included), filtered %.2f "
              "times per 1000 steps\n",
              res.rows_per_particle, per_1000_steps(res.near_filters));
  std::printf("neighbour skin at the end: %.3g <d>, the build's %.3g (the profile's, the thinnest the engine uses: "
              "%.3g)\n",
              res.skin, res.built_skin, profile.numerics.skin);
  std::printf("force passes, as each thread's last measurement chose: pair forces on %d of %d threads, prefetching "
              "neighbours' records on %d\n",
              res.pair_force_threads, threads, res.prefetching_threads);
  std::printf("particle-steps/s: %.4g\n", median);
  std::printf("particle-steps/s with the run's setup and closing checkpoint: %.4g (the last repetition's: %.1f and "
              "%.1f ms)\n",
              median_of(whole_rates), 1e3 * res.setup_seconds, 1e3 * res.closing_checkpoint_seconds);
  std::printf("ns per particle-step per core: %.2f\n", 1e9 * threads / median);
  std::printf("projected XXXS campaign (phi 0.60 -> 0.70, %.3g steps) at this N: %.1f h\n", xxxs_steps,
              xxxs_steps * N / median / 3600);
  if (o.phases) print_phases(res, o.steps);
  return median;
}

}  // namespace jamdem
