#pragma once
// FIRE minimisation of the elastic energy E_p = sum k_n delta^2 / 2 at a fixed
// box: the relaxation of a quasi-static (AQS) strain step (src/quasistatic.hpp).
// The same cells, neighbour lists, team decomposition and force kernel as the
// dynamics (src/engine.hpp), with the contact law's spring alone: the dashpot
// and the background damping vanish at rest, and FIRE brings its own
// dissipation. The per-particle passes are kernels/fire.hpp.
//
// FIRE 2.0 (Guenole et al. 2020) with its published parameters: N_delay = 20,
// f_inc = 1.1, f_dec = 0.5, alpha_start = 0.25, f_alpha = 0.99, semi-implicit
// Euler, the back-step x -= tau v / 2 at a restart, the initial delay, and
// tau_min = tau_0 / 50; tau_0 = t_c / 10 and tau_max = t_c / 5 (src/minimiser.cpp).
//
// An iteration: forces at the current positions; the sums P = F.v, |v|^2,
// |F|^2 and max |F_i| in id order; converged when max |F_i| is within the
// tolerance; else FIRE's control and one move. Iterations run in blocks in
// one parallel region, with two barriers an iteration (after the sums, after
// the move). Every decision is made by every thread from the same sums, so
// a minimisation gives the same bits on any thread count, and its memory
// (State::fire, and the velocities in ds) resumes it on the same bits.
#include <cstdint>

#include "kernels/cells.hpp"
#include "kernels/contact_forces.hpp"
#include "kernels/fire.hpp"
#include "kernels/neighbours.hpp"
#include "kernels/team_barrier.hpp"
#include "src/profile.hpp"
#include "src/state.hpp"

namespace jamdem {

class Minimiser {
 public:
  Minimiser(const Profile& profile, State& state);

  // Start a minimisation from the current positions, at rest.
  void start();
  // Positions or the box changed from outside (a revert): rebuild and
  // republish before the next force pass.
  void positions_changed() { republish_ = true; }

  struct Outcome {
    bool converged = false;
    double residual = 0;  // max |F_i| / (k_n <d>) at the last force pass
  };
  // Up to `count` iterations of the minimisation in progress (state.fire),
  // fewer when it converges; state.step counts the moves. Throws BlowUp
  // when a force or position is not finite.
  Outcome run(std::int64_t count);
  // Contact measurements at the current positions (for the observables).
  void measure();

  double force_tolerance() const { return tolerance_; }  // absolute, in force units
  const ContactMeasurements& contacts() const { return contacts_; }
  const NeighbourList& neighbours() const { return list_; }

 private:
  State& state_;
  ContactLaw spring_;
  double contact_time_, tau0_, tolerance_, force_unit_;
  double skin_, range_;
  bool republish_ = true;
  CellGrid grid_;
  NeighbourList list_;
  Decomposition threads_;
  TeamBarrier barrier_;
  PackedParticles packed_;
  ContactMeasurements contacts_;
  FireTerms terms_;
  struct alignas(64) Tally {
    double moved2 = 0;  // the thread's largest squared displacement since the build
  };
  std::vector<Tally> tallies_;
  double largest_moved2(int team) const;
  // Whether it rebuilt (the records then hold p and buffer `buffer`).
  bool rebuild_if_due(int team, double moved2, int buffer, Tally& mine);
};

}  // namespace jamdem
