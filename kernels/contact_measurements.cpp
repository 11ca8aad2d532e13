// ContactMeasurements' sizing, compiled once (not per ISA path, as the force
// pass that fills them is): it instantiates std::vector code that every path shares.
#include "kernels/contact_forces.hpp"

namespace jamdem {

void ContactMeasurements::resize(std::size_t particles, std::size_t entries) {  // not a team function
  for (auto& v : virial) v.resize(particles);
  energy.resize(particles);
  overlap_sum.resize(particles);
  overlap_max.resize(particles);
  contacts.resize(particles);
  in_contact.resize(entries);
}

}  // namespace jamdem
