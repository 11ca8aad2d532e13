#include "src/engine.hpp"

#include "kernels/integrate.hpp"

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

void Engine::advance(bool measure) {
  const double L = box_length();
  if (list_.builds == 0 ||
      2 * max_displacement_since_build(state_.particles, list_, L) >= list_.displacement_margin(L))
    rebuild();
  compute_contact_forces(state_.particles, list_, law_, L, dt_, measure ? &contacts_ : nullptr);
  integrate(state_.particles, L, dt_, background_viscosity_, measure ? &kinetic_ : nullptr);
  ++state_.step;
}

}  // namespace jamdem
