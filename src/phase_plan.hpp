#pragma once
// The protocol's phases and their lengths in steps (SPEC section 5): mixing
// at a fixed box, the fast compression to phi_start, relaxation, and the
// compression at the profile's rate.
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

// The protocol's phases, indexed by Phase.
std::vector<PhasePlan> phase_plan(const Profile& p);

// Steps of the whole protocol (preparation and compression).
std::int64_t protocol_steps(const Profile& profile);

}  // namespace jamdem
