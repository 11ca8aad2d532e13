#include "src/quasistatic.hpp"

#include <algorithm>
#include <cmath>

namespace jamdem {

double step_dissipation(double p_a, double V_a, double E_a, double p_b, double V_b, double E_b) {
  return -0.5 * (p_a + p_b) * (V_b - V_a) - (E_b - E_a);
}

bool is_quasistatic_event(double dissipated, double E_a, double E_b, double fraction) {
  return dissipated > fraction * std::max(E_a, E_b);
}

double next_trial_phi(double phi, double target, double step) {
  if (target > phi) return phi + step >= target ? target : phi + step;
  return phi - step <= target ? target : phi - step;
}

StepVerdict judge_step(QuasistaticMemory& m, bool event, const Quasistatic& q) {
  const double smallest = q.step_phi / std::ldexp(1.0, static_cast<int>(q.refine));
  if (event && m.step_phi > smallest * (1 + 1e-9)) {
    m.step_phi = std::max(0.5 * m.step_phi, smallest);
    m.homing = true;
    return StepVerdict::Undo;
  }
  if (event)
    m.homing = false;  // resolved: the steps may grow again after the next quiet one
  else if (!m.homing)
    m.step_phi = std::min(2 * m.step_phi, q.step_phi);
  return StepVerdict::Accept;
}

void remember_accepted(QuasistaticMemory& m, const Particles& p, std::int64_t step, double box, double pressure,
                       double energy, double coordination) {
  const std::size_t n = p.size();
  for (int a = 0; a < 3; ++a) {
    m.accepted_s[a].resize(n);
    m.accepted_image[a].resize(n);
  }
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t id = p.id[i];
    m.accepted_s[0][id] = p.sx[i], m.accepted_s[1][id] = p.sy[i], m.accepted_s[2][id] = p.sz[i];
    m.accepted_image[0][id] = p.imx[i], m.accepted_image[1][id] = p.imy[i], m.accepted_image[2][id] = p.imz[i];
  }
  m.has_accepted = true;
  m.accepted_step = step;
  m.accepted_box = box;
  m.accepted_pressure = pressure;
  m.accepted_energy = energy;
  m.accepted_coordination = coordination;
}

void restore_accepted(const QuasistaticMemory& m, Particles& p) {
  for (std::size_t i = 0; i < p.size(); ++i) {
    const std::uint32_t id = p.id[i];
    p.sx[i] = m.accepted_s[0][id], p.sy[i] = m.accepted_s[1][id], p.sz[i] = m.accepted_s[2][id];
    p.imx[i] = static_cast<std::int32_t>(m.accepted_image[0][id]);
    p.imy[i] = static_cast<std::int32_t>(m.accepted_image[1][id]);
    p.imz[i] = static_cast<std::int32_t>(m.accepted_image[2][id]);
    p.dsx[i] = p.dsy[i] = p.dsz[i] = 0;
  }
}

void accepted_positions(const QuasistaticMemory& m, std::vector<double> (&out)[3]) {
  for (int a = 0; a < 3; ++a) {
    out[a].resize(m.accepted_s[a].size());
    for (std::size_t id = 0; id < out[a].size(); ++id) out[a][id] = m.accepted_s[a][id] + m.accepted_image[a][id];
  }
}

}  // namespace jamdem
