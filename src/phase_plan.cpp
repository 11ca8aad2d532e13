#include "src/phase_plan.hpp"

#include <cmath>

namespace jamdem {

std::int64_t steps_between(double phi0, double phi1, double rate, double dt) {
  return static_cast<std::int64_t>(std::ceil(-std::log(phi1 / phi0) / (rate * dt)));
}

double phase_dt(const Profile& p, Phase phase) {
  return phase == Phase::Compression || phase == Phase::Done ? p.dt() : p.prepare_dt();
}

double compression_time(const Profile& p, const State& st, std::int64_t step) {
  // The legs started at st.legs_start_step: before it, every step was one
  // of prepare_dt. The second term is exactly 0 when the two agree.
  return static_cast<double>(step) * p.dt() + static_cast<double>(st.legs_start_step) * (p.prepare_dt() - p.dt());
}

PhasePlan leg_plan(const Profile& p, std::int64_t leg, double phi) {
  const Leg& l = p.protocol.legs[static_cast<std::size_t>(leg)];
  if (l.kind == Leg::Kind::Hold)
    return {Phase::Compression, 0.0, static_cast<std::int64_t>(std::ceil(l.hold_time * p.contact_time() / p.dt()))};
  if (l.phi == phi) return {Phase::Compression, 0.0, 0};
  const double rate = l.phi > phi ? -l.rate : l.rate;
  return {Phase::Compression, rate, steps_between(phi, l.phi, rate, p.dt())};
}

std::vector<PhasePlan> phase_plan(const Profile& p) {
  const Protocol& pr = p.protocol;
  const double dt = p.prepare_dt(), tc = p.contact_time();
  return {
      {Phase::Mix, 0.0, static_cast<std::int64_t>(std::ceil(pr.mix_time * tc / dt))},
      {Phase::FastCompression, pr.prepare_rate, steps_between(pr.phi_prepare, pr.phi_start, pr.prepare_rate, dt)},
      {Phase::Relax, 0.0, static_cast<std::int64_t>(std::ceil(pr.relax_time * tc / dt))},
      leg_plan(p, 0, pr.phi_start),
  };
}

std::int64_t legs_steps(const Profile& profile, std::int64_t first, double phi) {
  std::int64_t steps = 0;
  for (std::size_t k = static_cast<std::size_t>(first); k < profile.protocol.legs.size(); ++k) {
    const Leg& leg = profile.protocol.legs[k];
    // A quasi-static leg's steps are FIRE iterations, known only as they
    // come: counted at kQuasistaticIterationsEstimate a strain step.
    steps += profile.protocol.quasistatic()
                 ? static_cast<std::int64_t>(std::ceil(std::abs(leg.phi - phi) / profile.quasistatic.step_phi)) *
                       kQuasistaticIterationsEstimate
                 : leg_plan(profile, static_cast<std::int64_t>(k), phi).steps;
    if (leg.kind != Leg::Kind::Hold) phi = leg.phi;
  }
  return steps;
}

std::int64_t protocol_steps(const Profile& profile) {
  std::int64_t steps = 0;
  for (const PhasePlan& ph : phase_plan(profile))
    if (ph.phase != Phase::Compression) steps += ph.steps;
  return steps + legs_steps(profile, 0, profile.protocol.phi_start);
}

std::int64_t planned_steps(const Profile& profile, const State& st, double phi) {
  // (a quasi-static leg's plan is "until the target": estimated as before)
  if (st.phase != Phase::Compression || profile.protocol.quasistatic()) return protocol_steps(profile);
  const Leg& leg = profile.protocol.legs[static_cast<std::size_t>(st.leg)];
  return st.phase_start_step + st.phase_steps +
         legs_steps(profile, st.leg + 1, leg.kind == Leg::Kind::Hold ? phi : leg.phi);
}

}  // namespace jamdem
