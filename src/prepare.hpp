#pragma once
// Preparation (SPEC section 5): diameters drawn, spheres placed without
// overlap at a dilute phi by random sequential addition, random velocities.
// Every draw comes from the state's one generator. The later stages of the
// preparation (collisions, fast compression, relaxation) are phases of the
// campaign, driven like the production run.
#include "src/profile.hpp"
#include "src/state.hpp"

namespace jamdem {

State prepare(const Profile& profile);

double solid_volume(const Particles& p);  // sum of (pi/6) d^3
inline double box_for_phi(double solid, double phi) { return std::cbrt(solid / phi); }
double third_moment(const Particles& p);  // m3 = <d^3> / <d>^3

}  // namespace jamdem
