#include "src/engine.hpp"

#include "kernels/integrate.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace jamdem {

const char* phase_name(Phase p) {
  switch (p) {
    case Phase::Mix: return "mix";
    case Phase::FastCompression: return "fast-compression";
    case Phase::Relax: return "relax";
    case Phase::Compression: return "compression";
    case Phase::Done: return "done";
  }
  return "?";
}

Engine::Engine(const Profile& profile, State& state)
    : state_(state),
      law_{profile.scene.material.stiffness, profile.scene.material.viscosity},
      background_viscosity_(profile.scene.material.background_viscosity),
      growth_(profile.protocol.driving == "growth"),
      dt_(phase_dt(profile, state.phase)),
      skin_rule_(profile.numerics.skin * profile.scene.mean_diameter, profile.scene.mean_diameter),
      largest_diameter_(*std::max_element(state.particles.diameter.begin(), state.particles.diameter.end())),
      range_(largest_diameter_ + skin_rule_.floor()) {
  velocity_.resize(state.particles.size());
}

namespace {

// Ids of the particles whose `badness` is largest (non-finite first).
template <class Badness>
std::string worst_particles(const Particles& p, Badness badness) {
  std::vector<std::pair<double, std::uint32_t>> b;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double v = badness(i);
    b.push_back({std::isfinite(v) ? v : std::numeric_limits<double>::infinity(), p.id[i]});
  }
  const std::size_t k = std::min<std::size_t>(5, b.size());
  std::partial_sort(b.begin(), b.begin() + k, b.end(), std::greater<>());
  std::string out;
  for (std::size_t i = 0; i < k; ++i) out += (i ? ", " : "") + std::to_string(b[i].second);
  return out;
}

enum class Failure { None, BlowUp, BoxTooSmall };

}  // namespace

// The largest of the team's displacements of parity `parity`, NaN if any is.
double Engine::largest_moved2(int team, int parity) const {
  double moved2 = 0;
  for (int t = 0; t < team; ++t) {
    const double m = tallies_[static_cast<std::size_t>(t)].moved2[parity];
    moved2 = std::isnan(m) ? m : std::max(moved2, m);
  }
  return moved2;
}

std::vector<PassSeconds> Engine::pass_seconds() const {
  std::vector<PassSeconds> out;
  for (const ThreadTally& t : tallies_) out.push_back(t.passes);
  return out;
}

double Engine::inv_mass_scale_at(std::int64_t step) const {
  if (!growth_ || state_.phase != Phase::Compression) return 1.0;
  const double r = state_.box_length_at(step, dt_) / state_.legs_start_box;
  return r * r * r;
}

void Engine::change_dt(double dt) {
  if (dt == dt_) return;
  state_.particles.carry_velocities(dt_, dt);
  dt_ = dt;
}

void Engine::run(std::int64_t count, bool measure_last) {
  tallies_.resize(static_cast<std::size_t>(omp_get_max_threads()));
  Failure failure = Failure::None;
  std::int64_t done = 0;
  double failed_moved2 = 0;  // the displacement the failing step saw (moved2_ is the last block's)
#pragma omp parallel
  {
    const int team = omp_get_num_threads();
    ThreadTally& mine = tallies_[static_cast<std::size_t>(omp_get_thread_num())];
    double moved2 = moved2_;
    const bool timed = time_passes_;
    double clock = timed ? omp_get_wtime() : 0;
    // With time_passes: the seconds since the last mark, added to `pass`.
    const auto mark = [&](double PassSeconds::*pass) {
      if (!timed) return;
      const double now = omp_get_wtime();
      mine.passes.*pass += now - clock;
      clock = now;
    };
    for (std::int64_t k = 0; k < count; ++k) {
      // This step's parity: the published records and the displacements it
      // reads; the integration writes the other (kernels/packed_particles.hpp).
      const int buffer = static_cast<int>((state_.step + k) % 2), next = 1 - buffer;
      const double L = state_.box_length_at(state_.step + k, dt_);
      // This step's records, once, before the first pass that reads them:
      // the ghosts from `buffer`, the share's as the last step's integration
      // wrote them. A block's first step packs and publishes all of them
      // from p, which may have been changed between blocks (change_dt).
      bool records_ready = false;
      const auto refresh_records = [&] {
        if (k == 0)
          packed_.resize(state_.particles, threads_, buffer);
        else
          packed_.refresh_ghosts(threads_, buffer);
        records_ready = true;
      };
      if (k > 0) moved2 = largest_moved2(team, buffer);  // every thread the same maxima: the same decision
      const double moved = L * std::sqrt(moved2);
      const Failure f = !(moved < 0.25 * L) ? Failure::BlowUp : L < 2 * range_ ? Failure::BoxTooSmall : Failure::None;
      if (f != Failure::None) {
#pragma omp master
        failure = f, done = k, failed_moved2 = moved2;
        break;
      }
      // The rows the force pass runs over are renewed when used up (by the
      // shrinking box and the displacements), or when too thick for how
      // fast they are used up (src/skin_rule.hpp): filtered again from the
      // build as near rows where it still holds the near skin wanted, else
      // built again. Every thread computes it from the same values: the
      // same decisions.
      const double margin = list_.displacement_margin(L);
      const std::int64_t age = state_.step + k - rows_at_step_;
      const double left = margin - 2 * moved;
      const double use = std::max(list_.skin - left, 0.0) / static_cast<double>(std::max<std::int64_t>(age, 1));
      const double near_skin = skin_rule_.near_skin_for(use);
      const bool near = list_.builds > 0 && near_skin < list_.built_skin;  // near rows would be thinner than the build
      const bool renew = list_.builds > 0 && (left <= 0 || (age >= SkinRule::kAge &&
                                                           (near ? skin_rule_.worth_filtering(list_.skin, left, use)
                                                                 : skin_rule_.worth_thinning(list_.skin, left, use))));
      // A list built by another team (the thread count changed between
      // blocks) has the other team's shares and ghosts: it is built again
      // (no bit depends on when lists are built), and nothing is measured
      // over its shares, which may name threads this team lacks.
      const bool ours = list_.builds > 0 && threads_.team == team;
      // Whether the build still holds every pair within near_skin.
      const bool can_filter = renew && near && ours &&
                              near_skin <= list_.built_margin_left(
                                               L, L * moved_since_build(state_.particles, list_, threads_));
      // A box shrunk below twice a thick list's range: built again, thinner.
      const bool outgrown = list_.builds > 0 && L < 2 * (largest_diameter_ + list_.built_skin);
      if (!ours || outgrown || (renew && !can_filter)) {
        // Else the last build's skin (the floor for the first list: 0 raised to it).
        // The cell search needs the box to exceed twice the range; with the
        // profile's skin it does (checked above). A thicker skin keeps a
        // tenth of L to spare, so that a shrinking box does not outgrow it
        // again at the next step.
        const double skin = std::max(std::min(renew ? skin_rule_.skin_for(use) : list_.built_skin,
                                              0.45 * L - largest_diameter_),
                                     skin_rule_.floor());
        std::vector<double> busy(static_cast<std::size_t>(team));
        for (int t = 0; t < team; ++t) busy[static_cast<std::size_t>(t)] = tallies_[static_cast<std::size_t>(t)].busy;
        // Half lists where some thread may compute pair forces on this list
        // (src/force_pass_choice.hpp). No thread changes its choice before
        // the build's first barrier, so every thread reads the same.
        const bool half_lists = std::any_of(tallies_.begin(), tallies_.begin() + team,
                                            [](const ThreadTally& t) { return t.force_pass.may_use_pairs(); });
        const bool first_build = list_.builds == 0;
        const double build_start = omp_get_wtime();
        const double half_list_seconds =
            rebuild_neighbours(state_.particles, L, skin, grid_, list_, threads_, half_lists, &busy);
        mine.force_pass.begin_due_trial();
        mine.force_pass.lists_made(true, list_.pairs, half_list_seconds);
        mine.busy = 0;
        packed_.resize(state_.particles, threads_, buffer);  // this team's records, its exports published
        records_ready = true;
#pragma omp single
        {
          contacts_.resize(state_.particles.size(), list_.entries());
          rows_at_step_ = state_.step + k;
          if (first_build) setup_seconds_ = omp_get_wtime() - build_start;
        }
        moved2 = 0;
        if (renew && near_skin < skin)
          mine.force_pass.lists_made(false, list_.pairs,
                                     keep_near(packed_, state_.particles, L, near_skin, list_, threads_));
      } else if (renew) {
        refresh_records();
        mine.force_pass.lists_made(false, list_.pairs,
                                   keep_near(packed_, state_.particles, L, near_skin, list_, threads_));
#pragma omp single
        rows_at_step_ = state_.step + k;
        moved2 = 0;
      }
      mark(&PassSeconds::neighbours);
      const bool measure = measure_last && k == count - 1;
      const double start = omp_get_wtime();
      if (!records_ready) refresh_records();
      compute_contact_forces(packed_, state_.particles, list_, threads_, law_, L, dt_,
                             measure ? &contacts_ : nullptr, mine.force_pass.pass());
      if (!measure) mine.force_pass.timed(omp_get_wtime() - start);  // a measuring pass does more
      mark(&PassSeconds::forces);
      // The force pass read only records the other threads published for
      // this step: a thread may move its own particles at once.
      mine.moved2[next] = integrate(state_.particles, list_, threads_, packed_, next, L, dt_, background_viscosity_,
                                    measure ? &velocity_ : nullptr, inv_mass_scale_at(state_.step + k));
      // this thread's compute time: the measure of its speed
      mine.busy += omp_get_wtime() - start;
      mark(&PassSeconds::integration);
      step_barrier_.wait(team);
      mark(&PassSeconds::waiting);
    }
#pragma omp master
    if (failure == Failure::None) {
      done = count;
      moved2_ = largest_moved2(team, static_cast<int>((state_.step + count) % 2));
    }
  }
  state_.step += done;
  if (failure == Failure::BoxTooSmall)
    throw BlowUp("at step " + std::to_string(state_.step) + " the box side " + std::to_string(box_length()) +
                 " is below twice the interaction range " + std::to_string(range_) +
                 ": the minimum image would miss contacts; use more particles or a smaller skin");
  if (failure == Failure::BlowUp) {
    const Particles& p = state_.particles;
    throw BlowUp("the state blew up before step " + std::to_string(state_.step) + ": " +
                 (std::isfinite(failed_moved2) ? "a particle moved a quarter of the box since the last neighbour rows were made"
                                               : "positions are not finite") +
                 "; particles (ids) " + worst_particles(p, [&](std::size_t i) {
                   const double dx = minimum_image(p.sx[i] - list_.sx0[i]), dy = minimum_image(p.sy[i] - list_.sy0[i]),
                                dz = minimum_image(p.sz[i] - list_.sz0[i]);
                   return dx * dx + dy * dy + dz * dz;
                 }) +
                 ". Is numerics.dt_over_tc too large? The last checkpoint is kept");
  }
}

int Engine::threads_keeping(bool ForcePass::*kind) const {
  return static_cast<int>(std::count_if(tallies_.begin(), tallies_.end(),
                                        [&](const ThreadTally& t) { return t.force_pass.kept().*kind; }));
}

void Engine::check_overlaps(double limit) const {
  const Particles& p = state_.particles;
  double worst = 0;
  for (std::size_t i = 0; i < p.size(); ++i) worst = std::max(worst, contacts_.overlap_max[i] / p.diameter[i]);
  if (worst > limit)
    throw BlowUp("overlap of " + std::to_string(worst) + " diameters at step " + std::to_string(state_.step - 1) +
                 " (particles, ids: " + worst_particles(p, [&](std::size_t i) { return contacts_.overlap_max[i]; }) +
                 "): far beyond soft-sphere physics; the compression is too fast for k_n, or dt too large. "
                 "The last checkpoint is kept");
}

}  // namespace jamdem
