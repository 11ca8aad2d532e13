#pragma once
// The protocol's phases and their lengths in steps (SPEC section 5): mixing
// at a fixed box, the fast compression to phi_start, relaxation, and the
// production: the compression phase, one leg after the other
// (src/legs.hpp). The first three run at the preparation's time step
// (numerics.prepare_dt_over_tc), the legs at numerics.dt_over_tc.
#include <cstdint>
#include <vector>

#include "src/profile.hpp"
#include "src/state.hpp"

namespace jamdem {

struct PhasePlan {
  Phase phase;
  double rate;  // edot_v of the phase (0: fixed box)
  std::int64_t steps;
};

// Steps to strain a box at volumetric rate edot_v from phi0 to phi1
// (V ~ 1/phi, so edot_v t = -ln(phi1/phi0)).
std::int64_t steps_between(double phi0, double phi1, double rate, double dt);

// The time step of `phase` (Done: the compression's, its last).
double phase_dt(const Profile& p, Phase phase);

// The time at `step` of a state in the compression phase (or done), from the
// start of the preparation: the preparation's steps at its dt, then the
// legs'. With one dt for both it is step * dt, to the bit.
double compression_time(const Profile& p, const State& st, std::int64_t step);

// The preparation's phases and the first leg's, indexed by Phase.
std::vector<PhasePlan> phase_plan(const Profile& p);

// Leg `leg` of the production, begun at volume fraction `phi`: its signed
// rate (negative compresses) and its steps (for a pressure target, the
// steps to its phi_limit: it may end sooner).
PhasePlan leg_plan(const Profile& p, std::int64_t leg, double phi);

// Steps of the whole protocol (preparation and legs; a pressure leg counted
// to its phi_limit, and the legs after it from there). Quasi-static legs
// count kQuasistaticIterationsEstimate FIRE iterations a strain step: an
// estimate, for the progress line and campaign status.
inline constexpr std::int64_t kQuasistaticIterationsEstimate = 1000;
std::int64_t protocol_steps(const Profile& profile);

// Steps of the legs from `first` on, the first of them begun at `phi` (as
// protocol_steps counts them).
std::int64_t legs_steps(const Profile& profile, std::int64_t first, double phi);

// The steps a run in state `st`, at volume fraction `phi`, will have taken
// at its end: protocol_steps before the legs; in them, the leg under way's
// plan and the later legs' from its end, so that a branch's legs count
// from the branch point, not from phi_start.
std::int64_t planned_steps(const Profile& profile, const State& st, double phi);

}  // namespace jamdem
