#include "src/material.hpp"

#include <cmath>
#include <stdexcept>

namespace jamdem {

Collision collision(const Material& m, double d1, double d2) {
  Collision c;
  const double m1 = sphere_mass(m.density, d1), m2 = sphere_mass(m.density, d2);
  c.reduced_mass = m1 * m2 / (m1 + m2);
  c.eta = m.viscosity / (2 * c.reduced_mass);
  const double omega2 = m.stiffness / c.reduced_mass - c.eta * c.eta;
  if (!(omega2 > 0))
    throw std::invalid_argument(
        "contact.viscosity is so large that two spheres never bounce (overdamped: "
        "gamma_n^2 >= 4 m12 k_n); lower contact.viscosity or raise contact.stiffness");
  c.contact_time = std::numbers::pi / std::sqrt(omega2);
  c.restitution = std::exp(-c.eta * c.contact_time);
  return c;
}

double time_unit(const Material& m, double mean_diameter) {
  return std::sqrt(m.density * mean_diameter * mean_diameter * mean_diameter / m.stiffness);
}

}  // namespace jamdem
