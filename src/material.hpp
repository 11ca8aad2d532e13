#pragma once
// Material parameters and what follows from them: masses, the two-sphere
// collision (SPEC section 3), the time step and its stability limit.
#include <numbers>

namespace jamdem {

struct Material {
  double density = 0;
  double stiffness = 0;             // k_n
  double viscosity = 0;             // gamma_n
  double background_viscosity = 0;  // gamma_b
};

inline double sphere_mass(double density, double diameter) {
  return density * std::numbers::pi / 6 * diameter * diameter * diameter;
}

// Two-sphere collision without background damping (SPEC section 3).
struct Collision {
  double reduced_mass = 0;  // m12 = m_i m_j / (m_i + m_j)
  double eta = 0;           // gamma_n / (2 m12)
  double contact_time = 0;  // t_c = pi / sqrt(k/m12 - eta^2)
  double restitution = 0;   // exp(-eta t_c)
};

// Throws when the contact is overdamped (no bounce: k/m12 <= eta^2).
Collision collision(const Material& m, double d1, double d2);

// Largest dt / t_c the integrator is guaranteed stable at in a packing.
// Verlet is stable for omega dt < 2. Gershgorin's bound on the stiffness of
// a particle with z contacts gives omega_max^2 <= z * omega_pair^2 (equal
// smallest spheres, omega_pair = pi / t_c undamped), and z <= 12, so
// dt <= 2 / (sqrt(12) omega_pair) = (2 / (pi sqrt(12))) t_c = 0.184 t_c.
inline constexpr double kStableDtOverTc = 2.0 / (std::numbers::pi * 3.4641016151377544);

// Largest dt / t_c at which the speed-accuracy ensembles found every
// observable of the paper within its statistical noise (bench/speed-
// accuracy-ensemble; docs/results.md, "The time step"). Beyond it, up to
// the stability limit, a run is allowed with a warning in its log and in
// its series attribute dt_accuracy.
inline constexpr double kAccurateDtOverTc = 0.175;

// Time unit of a profile, t_u = sqrt(rho <d>^3 / k_n); rate labels are
// dimensionless rates edot t_u (the paper's simulation values have t_u = 0.4).
double time_unit(const Material& m, double mean_diameter);

}  // namespace jamdem
