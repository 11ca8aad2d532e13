#pragma once
// One row of the time series (SPEC section 6), computed from what the force
// and integration passes recorded at an output step. Global sums run over
// particles in id order on one thread: the same bits for any thread count
// and any memory order.
#include <array>
#include <cstdint>
#include <limits>

#include "src/engine.hpp"

namespace jamdem {

struct Sample {
  std::int64_t step = 0;
  double time = 0;
  double box_length = 0;
  double phi = 0;
  double strain_rate = 0;  // edot_v
  double pressure = 0;     // static, contact virial
  double pressure_kinetic = 0;
  std::array<double, 9> stress{};  // static stress tensor, row-major
  double kinetic_energy = 0;       // non-affine
  double potential_energy = 0;
  double energy_ratio = 0;  // K = E_k / E_p
  double affine_kinetic_energy = 0;
  double affine_energy_ratio = 0;  // K_a = E_ka / E_p
  std::int64_t contacts = 0;
  double coordination = 0;             // C = 2 M_c / N
  double coordination_nonrattler = 0;  // C*
  double rattler_fraction = 0;
  double bulk_modulus = 0;  // NaN unless K < K0 here and at the previous row
  double overlap_max = 0;   // relative to <d>
  double overlap_mean = 0;  // relative to <d>
  std::int64_t leg = 0;     // of the protocol (src/legs.hpp)
  // Quasi-static legs (src/quasistatic.hpp): the FIRE iterations of this
  // state's minimisation, its residual max |F_i| / (k_n <d>), and whether it
  // converged (1) or stopped at the cap (0); 0, NaN and -1 in dynamic rows.
  std::int64_t minimisation_iterations = 0;
  double minimisation_residual = std::numeric_limits<double>::quiet_NaN();
  std::int64_t minimisation_converged = -1;
};

// What a row is computed from: the contact measurements of a force pass at
// `step`, the lists they index, and the velocities (none: at rest).
struct MeasuredState {
  const State& state;
  const ContactMeasurements& contacts;
  const NeighbourList& list;
  const Velocities* velocities;
  std::int64_t step;
  double box_length;
  double inv_mass_scale;  // 1 but under growth
};
Sample observe(const Profile& profile, const MeasuredState& m, SeriesMemory& memory);

// The sample of the step just advanced with measure = true. `memory` holds
// the previous row (for the bulk modulus) and is updated.
Sample observe(const Profile& profile, const Engine& engine, SeriesMemory& memory);

}  // namespace jamdem
