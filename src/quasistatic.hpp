#pragma once
// Quasi-static (AQS) legs, protocol.driving = "quasistatic": the zero-rate
// limit of the compression. Each strain step changes the box affinely (a
// change of L alone: reduced positions stay) to the next volume fraction,
// then FIRE minimises E_p to mechanical equilibrium (src/minimiser.hpp); a
// series row is written at every accepted minimised state.
//
// Events. Between two minimised states a and b the work done on the packing
// is -(p_a + p_b)/2 (V_b - V_a) (the trapezoid of -p dV, exact for an elastic
// branch on which p is linear in V, and O(dV^3) otherwise), and an elastic
// step stores all of it: dE_p = -p dV at force balance. A step whose work
// exceeds the gain in E_p by more than quasistatic.dissipation E_p lost
// energy to a rearrangement: an event, in either direction of the strain.
//
// Events are counted from the first jammed state on: non-rattlers at least
// isostatic, C* >= 6 (below jamming a minimised state has E_p = 0 to the
// tolerance, and every step's work relaxes away).
//
// Refinement. A step with an event is undone (back to the last accepted
// state, which the State keeps) and halved, up to quasistatic.refine times,
// so that the event is resolved to dphi / 2^refine rather than merged with
// the next; while homing in after an undo the step does not grow; after an
// accepted event-free step outside homing it doubles back towards dphi.
#include <cstdint>
#include <vector>

#include "src/profile.hpp"
#include "src/state.hpp"

namespace jamdem {

// The isostatic coordination of frictionless spheres in three dimensions.
inline constexpr double kIsostatic = 6.0;

// The energy a step from state a to state b dissipated (pressure, volume,
// E_p of each).
double step_dissipation(double p_a, double V_a, double E_a, double p_b, double V_b, double E_b);

// Did it dissipate more than `fraction` of E_p?
bool is_quasistatic_event(double dissipated, double E_a, double E_b, double fraction);

// The next trial volume fraction from `phi` towards `target` (direction
// sign(target - phi)), a step of `step` at most: the target itself when
// the step would reach it.
double next_trial_phi(double phi, double target, double step);

// What becomes of a minimised state: undone (and the step halved), or
// accepted, with the step for the next one. Updates m.step_phi and m.homing.
enum class StepVerdict { Undo, Accept };
StepVerdict judge_step(QuasistaticMemory& m, bool event, const Quasistatic& q);

// The last accepted state := the particles now (id order), with its row's values.
void remember_accepted(QuasistaticMemory& m, const Particles& p, std::int64_t step, double box, double pressure,
                       double energy, double coordination);
// The particles back to the last accepted state (positions and images; at rest).
void restore_accepted(const QuasistaticMemory& m, Particles& p);
// The accepted state's unwrapped reduced positions s + image, id order.
void accepted_positions(const QuasistaticMemory& m, std::vector<double> (&out)[3]);

}  // namespace jamdem
