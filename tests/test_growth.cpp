// Growth-driven compression (protocol.driving = "growth"): a fixed box in
// which every diameter grows as d_0 g(t) and every mass, at constant density,
// as m_0 g^3. The engine runs it in the co-scaled frame (lengths in units of
// g: the strain-driven geometry, masses scaled, src/engine.hpp); here an
// independent integration in the laboratory frame, with growing diameters and
// masses in the fixed box, must give the same trajectory.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

#include <unistd.h>

#include "src/engine.hpp"
#include "src/prepare.hpp"
#include "src/run.hpp"
#include "src/snapshots.hpp"
#include "tests/support.hpp"

namespace jamdem::test {
namespace {

struct Lab {
  std::vector<double> x, dx, d0, m0;  // x and dx: 3 per particle
};

// One step of the engine's damped Verlet (kernels/integrate.cpp) in the lab
// frame: contact forces of the grown diameters g d_0 (spring and dashpot,
// the dashpot on the last step's displacements over dt), then
// dx <- keep dx + push F with the grown masses m_0 g^3.
void lab_step(Lab& s, double L0, double g, double dt, double k, double gamma, double gamma_b) {
  const std::size_t n = s.d0.size();
  std::vector<double> f(3 * n, 0.0);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = i + 1; j < n; ++j) {
      double r[3], u[3], r2 = 0, ur = 0;
      for (int a = 0; a < 3; ++a) {
        r[a] = s.x[3 * i + a] - s.x[3 * j + a];
        r[a] -= L0 * std::round(r[a] / L0);
        u[a] = (s.dx[3 * i + a] - s.dx[3 * j + a]) / dt;
        r2 += r[a] * r[a];
      }
      const double dist = std::sqrt(r2), sigma = g * 0.5 * (s.d0[i] + s.d0[j]);
      if (dist >= sigma) continue;
      for (int a = 0; a < 3; ++a) ur += u[a] * r[a] / dist;
      const double fn = k * (sigma - dist) - gamma * ur;
      for (int a = 0; a < 3; ++a) f[3 * i + a] += fn * r[a] / dist, f[3 * j + a] -= fn * r[a] / dist;
    }
  for (std::size_t i = 0; i < n; ++i) {
    const double m = s.m0[i] * g * g * g, a = 0.5 * gamma_b * dt / m;
    for (int c = 0; c < 3; ++c) {
      double& step = s.dx[3 * i + c];
      step = (1 - a) / (1 + a) * step + dt * dt / (m * (1 + a)) * f[3 * i + c];
      s.x[3 * i + c] += step;
    }
  }
}

// The largest distance between the engine's particles (L0 s, in the fixed
// box) and the lab frame's, after `steps` steps, for driving `driving`.
double largest_deviation(const std::string& driving, int steps) {
  const Profile profile = reduced_profile({"protocol.driving=" + driving, "contact.background_viscosity=0.05"});
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> unit(0, 1), size(0.8, 1.2), kick(-1e-3, 1e-3);
  const int n = 120;
  std::vector<double> d, s;
  for (int i = 0; i < n; ++i) {
    d.push_back(size(rng));
    for (int a = 0; a < 3; ++a) s.push_back(unit(rng));
  }
  double solid = 0;
  for (double di : d) solid += std::acos(-1.0) / 6 * di * di * di;
  const double L0 = std::cbrt(solid / 0.45);  // phi 0.45: random overlaps, forces everywhere
  State st = hand_built(d, s, L0, 1.0);
  Engine engine(profile, st);
  const double dt = engine.dt(), rate = -5e-3;
  st.strain_rate = rate;
  st.legs_start_box = L0;
  Lab lab;
  lab.d0 = d;
  for (int i = 0; i < n; ++i) {
    lab.m0.push_back(1 / st.particles.inv_mass[static_cast<std::size_t>(i)]);
    for (int a = 0; a < 3; ++a) lab.x.push_back(L0 * s[3 * i + a]);
  }
  std::vector<double> ds(3 * n);
  for (double& v : ds) v = kick(rng) / L0;
  for (int i = 0; i < n; ++i) {
    st.particles.dsx[i] = ds[3 * i], st.particles.dsy[i] = ds[3 * i + 1], st.particles.dsz[i] = ds[3 * i + 2];
    for (int a = 0; a < 3; ++a) lab.dx.push_back(L0 * ds[3 * i + a]);
  }
  for (int k = 0; k < steps; ++k)
    lab_step(lab, L0, L0 / st.box_length_at(k, dt), dt, profile.scene.material.stiffness,
             profile.scene.material.viscosity, profile.scene.material.background_viscosity);
  engine.run(steps, false);
  EXPECT_GT(L0 / st.box_length(dt), 1.025) << "the diameters grew by 2.5% and more";
  double worst = 0;
  const Particles& p = st.particles;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const std::size_t id = p.id[i];
    const double engine_x[3] = {p.sx[i] + p.imx[i], p.sy[i] + p.imy[i], p.sz[i] + p.imz[i]};
    for (int a = 0; a < 3; ++a) {
      const double u = L0 * engine_x[a] - lab.x[3 * id + a];
      worst = std::max(worst, std::abs(u - L0 * std::round(u / L0)));
    }
  }
  return worst / L0;
}

TEST(Growth, TheEngineFollowsALabFrameIntegrationOfGrowingDiametersAndMasses) {
  // The two agree to rounding, amplified by the contacts' chaos (measured:
  // 8e-14 of the box after 300 steps, 5e-12 after 1000, 4e-9 after 3000).
  const int steps = 1000;
  EXPECT_LT(largest_deviation("growth", steps), 1e-10) << "relative to the box";
  // Without the masses' growth (the strain-driven engine) the trajectories
  // part at once (3% of the box after 300 steps): the test sees the masses.
  EXPECT_GT(largest_deviation("strain", steps), 1e-3);
}

// A growth run end to end: the diameters in every snapshot are the
// prepared ones to the bit (the co-scaled frame: the laboratory's are g
// times them, one factor for all, so every d_i / d_j is kept exactly), and
// the series' box gives g with g^3 = phi / phi_start to rounding.
TEST(Growth, ARunKeepsTheSizeDistributionAndWritesTheCoScaledFrame) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("jamdem-growth-" + std::to_string(::getpid()));
  const Profile p = parse_profile(R"(
[scene]
particles = 300
seed = 5
[protocol]
mix_time = 20.0
prepare_rate = -1e-2
relax_time = 20.0
phi_start = 0.62
phi_end = 0.67
rate = -3e-4
driving = "growth"
[output]
every_phi = 5e-4
progress_every_s = 1000.0
[snapshots]
every_phi = 0.01
)", "<growth>");
  start_run(p, dir, false);
  const auto first = read_datasets(SnapshotWriter::file_of(dir, 0), "/");
  int snapshots = 1;
  for (; fs::exists(SnapshotWriter::file_of(dir, snapshots)); ++snapshots)
    EXPECT_EQ(read_datasets(SnapshotWriter::file_of(dir, snapshots), "/").at("diameter"), first.at("diameter"))
        << "snapshot " << snapshots;
  EXPECT_GE(snapshots, 5);
  const auto series = read_datasets(dir / "series.h5");
  std::vector<double> L(series.at("box_length").size() / 8), phi(L.size());
  std::memcpy(L.data(), series.at("box_length").data(), 8 * L.size());
  std::memcpy(phi.data(), series.at("phi").data(), 8 * phi.size());
  for (std::size_t i = 0; i < L.size(); ++i) {
    const double g = L[0] / L[i];
    EXPECT_NEAR(g * g * g, phi[i] / phi[0], 1e-13) << "row " << i;
  }
  EXPECT_NEAR(L[0] / L.back(), std::cbrt(0.67 / 0.62), 1e-3);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace jamdem::test
