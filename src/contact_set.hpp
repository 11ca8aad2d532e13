#pragma once
// The contact network as a set of pairs, for counting the contacts an event
// broke and made. A contact is a pair (id_i, id_j), id_i < id_j, kept as the
// double id_i 2^32 + id_j: exact (ids are below 2^25), independent of the
// memory order and the team, ascending in a sorted vector, and storable in a
// checkpoint's double arrays.
#include <cstdint>
#include <utility>
#include <vector>

#include "kernels/contact_forces.hpp"
#include "kernels/neighbours.hpp"
#include "kernels/particles.hpp"

namespace jamdem {

// The contacts of a measured state, from the engine's neighbour list and the
// force pass's contact flags (quasi-static states).
std::vector<double> contact_pairs(const Particles& p, const NeighbourList& list, const ContactMeasurements& c);

// The contacts of unwrapped reduced positions (id order) in a box of side L,
// with diameters in id order: the pairs closer than the mean of their
// diameters, found on a grid of cells (no neighbour list needed: dynamic
// events keep only the positions of their "before" row).
std::vector<double> frame_contacts(const std::vector<double> (&position)[3], const std::vector<double>& diameter,
                                   double L);

// The contacts broken and made from `before` to `after`.
std::pair<std::int64_t, std::int64_t> contact_changes(const std::vector<double>& before,
                                                      const std::vector<double>& after);

}  // namespace jamdem
