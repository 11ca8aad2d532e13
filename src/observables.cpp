#include "src/observables.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

#include "src/prepare.hpp"
#include "src/rattlers.hpp"

namespace jamdem {

Sample observe(const Profile& profile, const Engine& engine, SeriesMemory& memory) {
  const State& st = engine.state();
  const std::int64_t step = st.step - 1;  // the measured step is the one just advanced from
  const MeasuredState m{st,   engine.contacts(), engine.neighbours(), &engine.velocities(), step,
                        st.box_length_at(step, engine.dt()), engine.inv_mass_scale_at(step)};
  Sample s = observe(profile, m, memory);
  s.time = compression_time(profile, st, step);
  return s;
}

Sample observe(const Profile& profile, const MeasuredState& m, SeriesMemory& memory) {
  const State& st = m.state;
  const Particles& p = st.particles;
  const ContactMeasurements& c = m.contacts;
  const std::size_t n = p.size();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  Sample s;
  s.step = m.step;
  s.time = nan;
  s.box_length = m.box_length;
  const double L = s.box_length, V = L * L * L;
  s.phi = solid_volume(p) / V;
  s.strain_rate = st.strain_rate;
  s.leg = st.leg;

  double w[6] = {0, 0, 0, 0, 0, 0};
  double ep = 0, ek = 0, mass = 0, overlap_sum = 0, overlap_max = 0;
  std::int64_t ends = 0;
  // Sums in id order: the same bits whatever the particles' memory order.
  const std::vector<std::uint32_t> index = p.index_of_id();
  const Velocities* v = m.velocities;
  for (std::uint32_t i : index) {
    for (int k = 0; k < 6; ++k) w[k] += c.virial[k][i];
    ep += c.energy[i];
    const double inv_m = p.inv_mass[i] * m.inv_mass_scale;
    if (v) ek += 0.5 * (v->x[i] * v->x[i] + v->y[i] * v->y[i] + v->z[i] * v->z[i]) / inv_m;
    mass += 1 / inv_m;
    overlap_sum += c.overlap_sum[i];
    overlap_max = std::max(overlap_max, c.overlap_max[i]);
    ends += c.contacts[i];
  }
  Eigen::Matrix3d stress;
  stress << w[0], w[3], w[4], w[3], w[1], w[5], w[4], w[5], w[2];
  stress /= V;
  Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(s.stress.data()) = stress;
  s.pressure = stress.trace() / 3;
  s.pressure_kinetic = 2 * ek / (3 * V);
  s.kinetic_energy = ek;
  s.potential_energy = ep;
  s.energy_ratio = ep > 0 ? ek / ep : std::numeric_limits<double>::infinity();
  const double edot = st.strain_rate / 3;
  s.affine_kinetic_energy = mass * edot * edot * L * L / 8;
  s.affine_energy_ratio = ep > 0 ? s.affine_kinetic_energy / ep : std::numeric_limits<double>::infinity();
  s.contacts = ends / 2;
  s.coordination = static_cast<double>(ends) / static_cast<double>(n);
  const NeighbourList& list = m.list;
  const RattlerCount r = remove_rattlers(list.offset, list.neighbour, c.in_contact);
  s.rattler_fraction = static_cast<double>(r.rattlers) / static_cast<double>(n);
  s.coordination_nonrattler = r.rattlers < static_cast<std::int64_t>(n)
                                  ? 2.0 * static_cast<double>(r.contacts) / static_cast<double>(n - r.rattlers)
                                  : nan;
  const double d = profile.scene.mean_diameter;
  s.overlap_max = overlap_max / d;
  s.overlap_mean = ends > 0 ? overlap_sum / static_cast<double>(ends) / d : 0.0;

  // B = dp / d(eps_V), eps_V = -ln(V / V0) the volumetric compressive strain.
  const double K0 = profile.output.elastic_K0;
  s.bulk_modulus = nan;
  if (memory.has_previous && s.energy_ratio < K0 && memory.previous_energy_ratio < K0) {
    const double d_strain = -3 * std::log(L / memory.previous_box_length);
    if (d_strain != 0) s.bulk_modulus = (s.pressure - memory.previous_pressure) / d_strain;
  }
  memory.has_previous = true;
  memory.previous_pressure = s.pressure;
  memory.previous_box_length = L;
  memory.previous_energy_ratio = s.energy_ratio;
  return s;
}

}  // namespace jamdem
