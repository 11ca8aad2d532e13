#include "tests/support.hpp"

#include <gtest/gtest.h>
#include <hdf5.h>

#include <cmath>
#include <cstring>

#include "src/h5.hpp"
#include "src/prepare.hpp"

namespace jamdem::test {

Profile reduced_profile(const std::vector<std::string>& overrides) {
  const std::string text = R"(
[scene]
mean_diameter = 1.0
density = 1.0
[contact]
stiffness = 1.0
viscosity = 0.025
background_viscosity = 0.0
[numerics]
dt_over_tc = 0.02  # the paper's: the tests of the integrator are sized for it
)";
  return parse_profile(text, "<test>", overrides);
}

State hand_built(const std::vector<double>& diameters, const std::vector<double>& positions, double L,
                 double density) {
  State st;
  Particles& p = st.particles;
  p.resize(diameters.size());
  for (std::size_t i = 0; i < diameters.size(); ++i) {
    p.diameter[i] = diameters[i];
    p.inv_mass[i] = 1 / sphere_mass(density, diameters[i]);
    p.sx[i] = positions[3 * i];
    p.sy[i] = positions[3 * i + 1];
    p.sz[i] = positions[3 * i + 2];
  }
  st.phase_start_box = L;
  st.phase = Phase::Compression;
  st.phase_steps = 1 << 30;
  return st;
}

void strain_from_now(State& st, double dt, double rate) {
  st.phase_start_box = st.box_length(dt);
  st.phase_start_step = st.step;
  st.strain_rate = rate;
}

void compress_to(Engine& engine, State& st, double phi, double rate) {
  const double solid = solid_volume(st.particles);
  strain_from_now(st, engine.dt(), rate);
  while (solid / std::pow(st.box_length(engine.dt()), 3) < phi) engine.advance(false);
}

Reference brute_force_forces(const State& st, const ContactLaw& law, double L, double dt) {
  const Particles& p = st.particles;
  const std::size_t n = p.size();
  Reference ref;
  ref.fx.assign(n, 0);
  ref.fy.assign(n, 0);
  ref.fz.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      double r[3] = {p.sx[i] - p.sx[j], p.sy[i] - p.sy[j], p.sz[i] - p.sz[j]};
      double v[3] = {p.dsx[i] - p.dsx[j], p.dsy[i] - p.dsy[j], p.dsz[i] - p.dsz[j]};
      double dist2 = 0;
      for (int a = 0; a < 3; ++a) {
        r[a] -= std::round(r[a]);  // nearest periodic image
        r[a] *= L;
        v[a] *= L / dt;
        dist2 += r[a] * r[a];
      }
      const double dist = std::sqrt(dist2), overlap = 0.5 * (p.diameter[i] + p.diameter[j]) - dist;
      if (overlap <= 0) continue;
      ++ref.contacts;
      const double n_hat[3] = {r[0] / dist, r[1] / dist, r[2] / dist};
      const double vn = v[0] * n_hat[0] + v[1] * n_hat[1] + v[2] * n_hat[2];
      const double f = law.stiffness * overlap - law.viscosity * vn;
      ref.fx[i] += f * n_hat[0], ref.fx[j] -= f * n_hat[0];
      ref.fy[i] += f * n_hat[1], ref.fy[j] -= f * n_hat[1];
      ref.fz[i] += f * n_hat[2], ref.fz[j] -= f * n_hat[2];
    }
  return ref;
}

std::vector<double> doubles(const std::vector<char>& raw) {
  std::vector<double> v(raw.size() / sizeof(double));
  std::memcpy(v.data(), raw.data(), raw.size());
  return v;
}

std::vector<std::int64_t> integers(const std::vector<char>& raw) {
  std::vector<std::int64_t> v(raw.size() / sizeof(std::int64_t));
  std::memcpy(v.data(), raw.data(), raw.size());
  return v;
}

std::map<std::string, std::vector<char>> read_datasets(const std::filesystem::path& file, const std::string& group) {
  const h5::Handle f = h5::open_file(file.string(), H5F_ACC_RDONLY);  // also one a killed writer left marked
  h5::Handle g(h5::check(H5Gopen2(f, group.c_str(), H5P_DEFAULT), "open /" + group), H5Gclose);
  std::map<std::string, std::vector<char>> out;
  hsize_t count = 0;
  H5Gget_num_objs(g, &count);
  for (hsize_t k = 0; k < count; ++k) {
    char name[128];
    H5Gget_objname_by_idx(g, k, name, sizeof name);
    h5::Handle d(h5::check(H5Dopen2(g, name, H5P_DEFAULT), name), H5Dclose);
    h5::Handle type(H5Dget_type(d), H5Tclose);
    h5::Handle space(H5Dget_space(d), H5Sclose);
    std::vector<char> bytes(H5Sget_simple_extent_npoints(space) * H5Tget_size(type));
    h5::check(H5Dread(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, bytes.data()), name);
    out[name] = std::move(bytes);
  }
  return out;
}

void expect_identical_datasets(const std::map<std::string, std::vector<char>>& a,
                             const std::map<std::string, std::vector<char>>& b, const std::string& what) {
  ASSERT_EQ(a.size(), b.size());
  for (const auto& [name, bytes] : a) {
    ASSERT_TRUE(b.count(name)) << name << " is missing " << what;
    ASSERT_EQ(b.at(name).size(), bytes.size()) << name << " has another length " << what;
    EXPECT_TRUE(b.at(name) == bytes) << name << " differs " << what;  // not memcmp: an empty dataset's data() is null
  }
}

}  // namespace jamdem::test
