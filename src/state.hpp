#pragma once
// Everything that defines a run at a step boundary, and nothing that can be
// rebuilt (cells, neighbour lists): what a checkpoint stores.
#include <cmath>
#include <cstdint>
#include <vector>

#include "kernels/particles.hpp"
#include "src/event_record.hpp"
#include "src/random.hpp"
#include "src/snapshots.hpp"

namespace jamdem {

// The protocol's phases, in order (SPEC section 5).
enum class Phase : std::int32_t { Mix = 0, FastCompression = 1, Relax = 2, Compression = 3, Done = 4 };
const char* phase_name(Phase p);

// What the time series carries from one output to the next.
struct SeriesMemory {
  double next_output_phi = 0;  // the next phi level that triggers a row
  std::int64_t next_output_step = 0;  // in a hold (no phi levels): the next step that does
  std::int64_t rows = 0;       // rows written so far
  bool has_previous = false;   // the previous row, for the bulk modulus
  double previous_pressure = 0;
  double previous_box_length = 0;
  double previous_energy_ratio = 0;
};

// A FIRE minimisation in progress (src/minimiser.hpp); its velocities are
// the particles' ds.
struct FireMemory {
  double tau = 0;    // FIRE's time step
  double alpha = 0;  // its mixing
  std::int64_t positive = 0;    // consecutive iterations with P = F.v > 0
  std::int64_t iterations = 0;  // of this minimisation
};

// The quasi-static strain steps (src/quasistatic.hpp): the step now, and the
// last accepted minimised state, which a step with an event is undone to
// when it can still be halved.
struct QuasistaticMemory {
  double step_phi = 0;  // the strain step in phi (refined near events)
  double trial_phi = 0;  // the volume fraction of the state being minimised
  double target_phi = 0;  // where the leg goes (a pressure leg: its phi_limit)
  double accepted_phi = 0;
  bool homing = false;  // a step was undone since the last event: do not lengthen it
  bool has_accepted = false;  // in this leg
  std::int64_t accepted_step = 0;
  double accepted_box = 0, accepted_pressure = 0, accepted_energy = 0, accepted_coordination = 0;
  std::vector<double> accepted_s[3];      // reduced positions, id order
  std::vector<double> accepted_image[3];  // periodic images crossed, id order
  std::vector<double> accepted_contacts;  // its contacts (src/quasistatic.hpp: contact_pairs)
};

struct State {
  Particles particles;
  std::int64_t step = 0;  // steps since the start of preparation
  Phase phase = Phase::Mix;
  std::int64_t phase_start_step = 0;
  std::int64_t phase_steps = 0;  // length of the current phase
  double phase_start_box = 0;    // L at the start of the phase
  double strain_rate = 0;        // edot_v of the phase (volumetric, per time)
  // The production's legs (src/legs.hpp): the one under way (Compression),
  // and where the first began.
  std::int64_t leg = 0;
  std::int64_t legs_start_step = 0;
  double legs_start_box = 0;
  Random rng;
  SeriesMemory series;
  EventMemory events;
  SnapshotMemory snapshots;
  FireMemory fire;
  QuasistaticMemory quasistatic;

  // L(t) = L_phase exp(edot_v / 3 (t - t_phase)), evaluated from the step
  // count rather than multiplied up step by step, so it carries no
  // accumulated rounding even after 1e10 steps at the slowest rates.
  double box_length_at(std::int64_t at_step, double dt) const {
    return phase_start_box *
           std::exp(strain_rate / 3 * dt * static_cast<double>(at_step - phase_start_step));
  }
  double box_length(double dt) const { return box_length_at(step, dt); }
  bool phase_done() const { return step >= phase_start_step + phase_steps; }
};

}  // namespace jamdem
