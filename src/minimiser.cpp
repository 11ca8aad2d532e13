#include "src/minimiser.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "kernels/dispatch.hpp"
#include "src/engine.hpp"

namespace jamdem {

namespace {

// FIRE 2.0's parameters (Guenole et al. 2020, table 1).
constexpr std::int64_t kDelay = 20;
constexpr double kIncrease = 1.1, kDecrease = 0.5, kAlphaStart = 0.25, kAlphaShrink = 0.99;
// FIRE's time step, in units of the contact time t_c of the two smallest
// spheres (undamped: their spring's half period is t_c). It starts at
// t_c/10 and may grow to t_c/5: semi-implicit Euler is stable while
// omega tau < 2, and a particle's highest frequency with Z springs is about
// sqrt(Z/2) times its pair's, pi/t_c. Measured (N = 300, phi 0.66 -> 0.67,
// 10 steps): tau_max = t_c/20, /10, /6.7, /5, /3.3 took 62, 51, 45, 44 and 42
// thousand iterations; t_c/2 and beyond went unstable and restarted often,
// 204 thousand.
constexpr double kStartStepOverTc = 0.1, kMaxStepOverTc = 0.2, kMinStepOverTc = kStartStepOverTc / 50;

}  // namespace

Minimiser::Minimiser(const Profile& profile, State& state)
    : state_(state),
      spring_{profile.scene.material.stiffness, 0.0},
      contact_time_(profile.contact_time()),
      tau0_(kStartStepOverTc * contact_time_),
      tolerance_(profile.quasistatic.force_tolerance * profile.scene.material.stiffness * profile.scene.mean_diameter),
      force_unit_(profile.scene.material.stiffness * profile.scene.mean_diameter),
      skin_(profile.numerics.skin * profile.scene.mean_diameter),
      range_(*std::max_element(state.particles.diameter.begin(), state.particles.diameter.end()) + skin_) {
  terms_.resize(state.particles.size());
}

void Minimiser::start() {
  Particles& p = state_.particles;
  std::fill(p.dsx.begin(), p.dsx.end(), 0.0);
  std::fill(p.dsy.begin(), p.dsy.end(), 0.0);
  std::fill(p.dsz.begin(), p.dsz.end(), 0.0);
  state_.fire = FireMemory{tau0_, kAlphaStart, 0, 0};
  republish_ = true;
}

// The team's largest squared displacement since the build, NaN if any is.
double Minimiser::largest_moved2(int team) const {
  double moved2 = 0;
  for (int t = 0; t < team; ++t) {
    const double m = tallies_[static_cast<std::size_t>(t)].moved2;
    moved2 = std::isnan(m) ? m : std::max(moved2, m);
  }
  return moved2;
}

// As the engine's rule (src/engine.cpp): every thread takes the same
// decision from the same maxima; a list of another team is rebuilt.
bool Minimiser::rebuild_if_due(int team, double moved2, int buffer, Tally& mine) {
  const double L = state_.box_length(tau0_);
  if (list_.builds > 0 && threads_.team == team && !republish_ && 2 * L * std::sqrt(moved2) < list_.displacement_margin(L))
    return false;
  barrier_.wait(team);  // every thread has read the tallies before any resets its own
  rebuild_neighbours(state_.particles, L, skin_, grid_, list_, threads_, false);  // full lists only
  packed_.resize(state_.particles, threads_, buffer);  // the records the next force pass reads
  mine.moved2 = 0;
#pragma omp single
  {
    contacts_.resize(state_.particles.size(), list_.entries());
    republish_ = false;
  }
  return true;
}

Minimiser::Outcome Minimiser::run(std::int64_t count) {
  const double L = state_.box_length(tau0_);
  if (L < 2 * range_)
    throw BlowUp("the box side " + std::to_string(L) + " is below twice the interaction range " +
                 std::to_string(range_) + ": the minimum image would miss contacts; use more particles");
  tallies_.resize(static_cast<std::size_t>(omp_get_max_threads()));
  const double tau_max = kMaxStepOverTc * contact_time_, tau_min = kMinStepOverTc * contact_time_;
  const double tolerance2 = tolerance_ * tolerance_;
  FireMemory final_memory;
  std::int64_t moves = 0;
  FireSums last{};
  bool blew_up = false;
#pragma omp parallel
  {
    const int team = omp_get_num_threads();
    Tally& mine = tallies_[static_cast<std::size_t>(omp_get_thread_num())];
    FireMemory fire = state_.fire;  // every thread the same copy, updated alike
    std::int64_t k = 0;
    FireSums sums{};
    for (; k < count; ++k) {
      const int buffer = static_cast<int>((state_.step + k) % 2);
      const double moved2 = largest_moved2(team);
      if (!(std::sqrt(moved2) < 0.25)) {  // a quarter of the box, or not finite: the same on every thread
#pragma omp master
        blew_up = true;
        break;
      }
      // FIRE moves write no records: packed again from p, unless the build just did
      if (!rebuild_if_due(team, moved2, buffer, mine)) packed_.refresh(state_.particles, threads_, buffer);
      compute_contact_forces(packed_, state_.particles, list_, threads_, spring_, L, tau0_);
      fire_terms(state_.particles, threads_, L, terms_);
      barrier_.wait(team);
      sums = fire_sums(terms_);
      if (!(sums.force2_max > tolerance2)) break;  // converged, or NaN (the caller throws)
      FireMove move;
      if (sums.power > 0) {
        if (++fire.positive > kDelay) {
          fire.tau = std::min(fire.tau * kIncrease, tau_max);
          fire.alpha *= kAlphaShrink;
        }
        move.keep = 1 - fire.alpha;
        move.mix = fire.alpha * std::sqrt(sums.speed2 / sums.force2);
      } else {
        fire.positive = 0;
        if (fire.iterations >= kDelay) {
          if (fire.tau * kDecrease >= tau_min) fire.tau *= kDecrease;
          fire.alpha = kAlphaStart;
        }
        move.restart = true;
      }
      move.tau = fire.tau;
      ++fire.iterations;
      mine.moved2 = fire_move(state_.particles, list_, threads_, packed_, 1 - buffer, L, move);
      barrier_.wait(team);
    }
#pragma omp master
    {
      final_memory = fire;
      moves = k;
      last = sums;
    }
  }
  state_.fire = final_memory;
  state_.step += moves;
  if (blew_up || !std::isfinite(last.force2_max) || !std::isfinite(last.power))
    throw BlowUp("the minimisation blew up at step " + std::to_string(state_.step) +
                 ": a force or position is not finite. The last checkpoint is kept");
  return {!(last.force2_max > tolerance2), std::sqrt(last.force2_max) / force_unit_};
}

void Minimiser::measure() {
  const double L = state_.box_length(tau0_);
  const int buffer = static_cast<int>(state_.step % 2);
  tallies_.resize(static_cast<std::size_t>(omp_get_max_threads()));
#pragma omp parallel
  {
    const int team = omp_get_num_threads();
    Tally& mine = tallies_[static_cast<std::size_t>(omp_get_thread_num())];
    if (!rebuild_if_due(team, largest_moved2(team), buffer, mine)) packed_.refresh(state_.particles, threads_, buffer);
    compute_contact_forces(packed_, state_.particles, list_, threads_, spring_, L, tau0_, &contacts_);
    barrier_.wait(team);
  }
}

}  // namespace jamdem
