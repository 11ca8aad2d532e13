#pragma once
// The particles at a measured row of the series, in id order: what the event
// detector remembers and what a snapshot writes.
#include <vector>

#include "kernels/integrate.hpp"
#include "kernels/particles.hpp"

namespace jamdem {

struct Frame {
  std::vector<double> position[3];  // unwrapped reduced positions s + image at the row's step
  std::vector<double> velocity[3];  // non-affine velocity v(t), profile units
  std::size_t size() const { return position[0].size(); }
};

// The frame of the row just measured: after a measuring step the particles
// sit at t + dt, so the row's positions are s - ds. Without `velocity`, the
// particles are taken at rest at their current positions (hand-built states).
Frame frame_of(const Particles& p, const Velocities* velocity);

// The particles' diameters in id order (a frame's order).
std::vector<double> diameters_of(const Particles& p);

}  // namespace jamdem
