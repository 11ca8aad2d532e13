#pragma once
// One row of the time series (SPEC section 6), computed from what the force
// and integration passes recorded at an output step. Global sums run over
// particles in id order on one thread: the same bits for any thread count
// and any memory order.
#include <array>
#include <cstdint>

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
};

// The sample of the step just advanced with measure = true. `memory` holds
// the previous row (for the bulk modulus) and is updated.
Sample observe(const Profile& profile, const Engine& engine, SeriesMemory& memory);

}  // namespace jamdem
