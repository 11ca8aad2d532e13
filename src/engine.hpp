#pragma once
// Advances a State one step at a time, in the one fixed order of a step:
//
//   1. L(t) from the step count (the affine map: reduced positions are left alone);
//   2. neighbour rebuild with Morton reorder, when the rebuild rule says so
//      (kernels/neighbours.hpp), at the skin of src/skin_rule.hpp, or near
//      rows filtered from the last build (keep_near there);
//   3. contact forces at t (and, at output steps, the contact measurements);
//   4. Verlet integration to t + dt (and, at output steps, v(t) and E_k);
//   5. step += 1, so L becomes L(t + dt).
//
// Steps run in blocks inside one OpenMP parallel region, with one barrier a
// step, after the integration (kernels/team_barrier.hpp): every thread then
// takes the same rebuild decision from the same per-thread maxima, and no
// fork or join is paid per step. A thread may integrate as soon as its own
// forces are done, because the force pass reads the other threads'
// particles only from the records they published for this step, and they
// publish the next step's into a second buffer (kernels/packed_particles.hpp).
// Checkpoints are taken only between steps.
//
// Growth-driven compression (protocol.driving = "growth": a fixed box L_0,
// every diameter d_0 g(t) and, at constant density, every mass m_0 g^3)
// runs in the co-scaled frame, lengths in units of g: there the box is
// L = L_0 / g, the strain-driven box at the same phi, and the diameters are
// d_0. The contact force is g times the co-scaled one and the velocities g
// times theirs, so the laboratory equation m_0 g^3 L_0 s'' = F - gamma_b L_0 s'
// divided by g is the strain-driven step's with every mass m_0 g^3: the
// only change is the integration's inverse-mass factor (L / L_0)^3
// (tests/test_growth.cpp checks it against a laboratory-frame integration).
#include "kernels/cells.hpp"
#include "kernels/contact_forces.hpp"
#include "kernels/integrate.hpp"
#include "kernels/neighbours.hpp"
#include "kernels/team_barrier.hpp"
#include "src/force_pass_choice.hpp"
#include "src/skin_rule.hpp"
#include "src/phase_plan.hpp"
#include "src/profile.hpp"
#include "src/state.hpp"

#include <stdexcept>
#include <vector>

namespace jamdem {

// The state stopped making physical sense: non-finite positions, or
// particles moving or overlapping by absurd amounts (a dt far too large,
// a corrupted input). The message names the step and the particles.
struct BlowUp : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Wall seconds one thread spent in each pass of its steps (Engine::time_passes).
struct PassSeconds {
  double neighbours = 0;   // rebuild checks; at a rebuild the Morton sort, lists, shares and records, its barriers included
  double forces = 0;       // the force pass: record refresh, forces (and at output steps the measurements)
  double integration = 0;  // the Verlet step and the exports' publishing
  double waiting = 0;      // at the step's barrier
  double total() const { return neighbours + forces + integration + waiting; }
};

class Engine {
 public:
  Engine(const Profile& profile, State& state);

  // `count` steps; with `measure_last`, the last one records the observables'
  // inputs at its time. Throws BlowUp, before any further step, when the
  // state has blown up.
  void run(std::int64_t count, bool measure_last);
  void advance(bool measure) { run(1, measure); }
  // Throw BlowUp if any overlap exceeds `limit` diameters (after a measuring step).
  void check_overlaps(double limit) const;

  // The time step from now on (a new phase's): the displacements of the last
  // step are scaled to it, so that velocities carry over (the next block
  // packs and publishes every record afresh, as after any change to the
  // particles between blocks).
  void change_dt(double dt);
  double dt() const { return dt_; }
  // The factor on every inverse mass at `step`: 1, or under growth-driven
  // compression (protocol.driving = "growth") in the legs (L / L_0)^3, the
  // masses growing with the diameters at constant density.
  double inv_mass_scale_at(std::int64_t step) const;
  double box_length() const { return state_.box_length(dt_); }
  const State& state() const { return state_; }
  const NeighbourList& neighbours() const { return list_; }
  // How many threads' last trials kept `kind` (&ForcePass::prefetch or
  // &ForcePass::pairs; src/force_pass_choice.hpp); during a trial a thread
  // takes every kind in turn, whatever it kept.
  int threads_keeping(bool ForcePass::*kind) const;
  const ContactMeasurements& contacts() const { return contacts_; }
  const Velocities& velocities() const { return velocity_; }  // v(t) of the last measured step
  const ContactLaw& law() const { return law_; }
  // Time each pass of every step on every thread from now on (a few clock
  // reads a step; no bit changes); pass_seconds() holds the sums, a thread each.
  void time_passes(bool on) { time_passes_ = on; }
  std::vector<PassSeconds> pass_seconds() const;
  // The wall seconds of this engine's first list build, its memory's first
  // touch included (0 before it): the run's setup, which LAMMPS's Loop time,
  // for one, leaves out (jamdem bench).
  double setup_seconds() const { return setup_seconds_; }

 private:
  State& state_;
  ContactLaw law_;
  double background_viscosity_;
  bool growth_;
  double dt_;
  SkinRule skin_rule_;
  std::int64_t rows_at_step_ = 0;  // when the rows in use were made (a build, or near rows)
  CellGrid grid_;
  NeighbourList list_;
  Decomposition threads_;     // the team's shares, ghosts and exports, built with the list
  TeamBarrier step_barrier_;  // the barrier that ends a step
  PackedParticles packed_;  // the force pass's per-thread records, sized at each list build
  ContactMeasurements contacts_;
  Velocities velocity_;
  double largest_diameter_;
  double range_;          // largest interaction range with the profile's skin (the thinnest), sigma_max + skin
  double moved2_ = 0;     // largest squared reduced displacement since the build
  // What each thread's integration reports, a cache line per thread (each
  // writes its own every step, all read all).
  struct alignas(64) ThreadTally {
    double moved2[2] = {0, 0};  // its largest squared displacement since the build, by step parity
    double busy = 0;            // its compute seconds since the last list build (its speed)
    PassSeconds passes;         // with time_passes
    ForcePassChoice force_pass;  // how its force pass goes
  };
  bool time_passes_ = false;
  double setup_seconds_ = 0;
  std::vector<ThreadTally> tallies_;
  double largest_moved2(int team, int parity) const;
};

}  // namespace jamdem
