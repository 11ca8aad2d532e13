#include "src/engine.hpp"

#include "kernels/integrate.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace jamdem {

const char* phase_name(Phase p) {
  switch (p) {
    case Phase::Mix: return "mix";
    case Phase::FastCompression: return "fast-compression";
    case Phase::Relax: return "relax";
    case Phase::Compression: return "compression";
    case Phase::Done: return "done";
  }
  return "?";
}

Engine::Engine(const Profile& profile, State& state)
    : state_(state),
      law_{profile.scene.material.stiffness, profile.scene.material.viscosity},
      background_viscosity_(profile.scene.material.background_viscosity),
      dt_(profile.dt()),
      skin_(profile.numerics.skin * profile.scene.mean_diameter) {}

void Engine::rebuild() { rebuild_neighbours(state_.particles, box_length(), skin_, grid_, list_); }

namespace {

// Ids of the particles whose `badness` is largest (non-finite first).
template <class Badness>
std::string worst_particles(const Particles& p, Badness badness) {
  std::vector<std::pair<double, std::uint32_t>> b;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double v = badness(i);
    b.push_back({std::isfinite(v) ? v : std::numeric_limits<double>::infinity(), p.id[i]});
  }
  const std::size_t k = std::min<std::size_t>(5, b.size());
  std::partial_sort(b.begin(), b.begin() + k, b.end(), std::greater<>());
  std::string out;
  for (std::size_t i = 0; i < k; ++i) out += (i ? ", " : "") + std::to_string(b[i].second);
  return out;
}

}  // namespace

void Engine::advance(bool measure) {
  const double L = box_length();
  const double moved = list_.builds ? max_displacement_since_build(state_.particles, list_, L) : 0.0;
  if (!(moved < 0.25 * L)) {
    const Particles& p = state_.particles;
    throw BlowUp("the state blew up before step " + std::to_string(state_.step) + ": " +
                 (std::isfinite(moved) ? "a particle moved a quarter of the box since the last neighbour build"
                                       : "positions are not finite") +
                 "; particles (ids) " + worst_particles(p, [&](std::size_t i) {
                   const double dx = minimum_image(p.sx[i] - list_.sx0[i]), dy = minimum_image(p.sy[i] - list_.sy0[i]),
                                dz = minimum_image(p.sz[i] - list_.sz0[i]);
                   return dx * dx + dy * dy + dz * dz;
                 }) +
                 ". Is numerics.dt_over_tc too large? The last checkpoint is kept");
  }
  if (list_.builds == 0 || 2 * moved >= list_.displacement_margin(L)) rebuild();
  compute_contact_forces(state_.particles, list_, law_, L, dt_, measure ? &contacts_ : nullptr);
  integrate(state_.particles, L, dt_, background_viscosity_, measure ? &kinetic_ : nullptr);
  ++state_.step;
}

void Engine::check_overlaps(double limit) const {
  const Particles& p = state_.particles;
  double worst = 0;
  for (std::size_t i = 0; i < p.size(); ++i) worst = std::max(worst, contacts_.overlap_max[i] / p.diameter[i]);
  if (worst > limit)
    throw BlowUp("overlap of " + std::to_string(worst) + " diameters at step " + std::to_string(state_.step - 1) +
                 " (particles, ids: " + worst_particles(p, [&](std::size_t i) { return contacts_.overlap_max[i]; }) +
                 "): far beyond soft-sphere physics; the compression is too fast for k_n, or dt too large. "
                 "The last checkpoint is kept");
}

}  // namespace jamdem
