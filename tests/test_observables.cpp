// Observables on hand-built configurations with known answers.
#include <gtest/gtest.h>

#include <cmath>

#include "src/observables.hpp"
#include "tests/support.hpp"

namespace jamdem::test {
namespace {

// A simple cubic lattice of n^3 equal spheres of diameter d at spacing a < d,
// at rest: every sphere has 6 contacts of overlap d - a.
struct Lattice {
  int n = 6;
  double d = 1.0, a = 0.98;
  Profile profile = reduced_profile({"scene.size_ratio=1.0"});
  State st;
  Lattice() {
    std::vector<double> pos;
    for (int z = 0; z < n; ++z)
      for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) pos.insert(pos.end(), {(x + 0.5) / n, (y + 0.5) / n, (z + 0.5) / n});
    st = hand_built(std::vector<double>(n * n * n, d), pos, n * a, 1.0);
  }
};

TEST(Observables, CompressedSimpleCubicLattice) {
  Lattice lat;
  Engine engine(lat.profile, lat.st);
  SeriesMemory memory;
  engine.advance(true);
  const Sample s = observe(lat.profile, engine, memory);
  const double N = lat.n * lat.n * lat.n, V = std::pow(lat.n * lat.a, 3), delta = lat.d - lat.a;
  EXPECT_EQ(s.contacts, 3 * static_cast<std::int64_t>(N));
  EXPECT_DOUBLE_EQ(s.coordination, 6.0);
  EXPECT_DOUBLE_EQ(s.coordination_nonrattler, 6.0);
  EXPECT_DOUBLE_EQ(s.rattler_fraction, 0.0);
  // p = (1/3V) sum_c f_c . r_c = (1/3V) 3N (k delta) a
  EXPECT_NEAR(s.pressure, N * delta * lat.a / V, 1e-12);
  EXPECT_NEAR(s.stress[0], s.pressure, 1e-12);  // isotropic: sigma_xx = p
  EXPECT_NEAR(s.stress[1], 0.0, 1e-14);         // no shear
  EXPECT_NEAR(s.potential_energy, 0.5 * 3 * N * delta * delta, 1e-12);
  EXPECT_NEAR(s.overlap_max, delta / lat.d, 1e-12);
  EXPECT_NEAR(s.overlap_mean, delta / lat.d, 1e-12);
  EXPECT_NEAR(s.phi, N * std::acos(-1.0) / 6 / V, 1e-12);
  EXPECT_LT(s.kinetic_energy, 1e-20 * s.potential_energy);  // at rest; forces cancel up to round-off
}

TEST(Observables, KineticAndAffineEnergy) {
  Lattice lat;
  lat.a = 1.2;  // no contacts
  lat.st.phase_start_box = lat.n * lat.a;
  const double v = 0.01;  // every sphere moving along x
  Engine engine(lat.profile, lat.st);
  for (double& ds : lat.st.particles.dsx) ds = v * engine.dt() / lat.st.phase_start_box;
  lat.st.strain_rate = -3e-4;
  SeriesMemory memory;
  engine.advance(true);
  const Sample s = observe(lat.profile, engine, memory);
  const double mass = std::acos(-1.0) / 6, N = lat.n * lat.n * lat.n;
  EXPECT_NEAR(s.kinetic_energy, 0.5 * N * mass * v * v, 1e-15);
  EXPECT_EQ(s.contacts, 0);
  EXPECT_TRUE(std::isinf(s.energy_ratio));
  EXPECT_TRUE(std::isnan(s.coordination_nonrattler));  // all rattlers
  EXPECT_NEAR(s.affine_kinetic_energy, N * mass * 1e-8 * std::pow(lat.n * lat.a, 2) / 8, 1e-15);
  EXPECT_NEAR(s.pressure_kinetic, 2 * s.kinetic_energy / (3 * std::pow(lat.n * lat.a, 3)), 1e-18);
}

TEST(Observables, BulkModulusOfAnAffinelyCompressedLattice) {
  // Two outputs of a lattice compressed affinely from spacing a1 to a2:
  // p(a) = k (d - a) / a^2 for simple cubic, so B = dp / d(eps_V) with
  // eps_V = -3 ln a is known exactly from the two pressures.
  Lattice lat;
  Engine engine(lat.profile, lat.st);
  SeriesMemory memory;
  engine.advance(true);
  const Sample first = observe(lat.profile, engine, memory);
  EXPECT_TRUE(std::isnan(first.bulk_modulus));  // no previous row
  Lattice second_lattice;
  second_lattice.a = 0.975;
  second_lattice.st.phase_start_box = second_lattice.n * second_lattice.a;
  Engine second(second_lattice.profile, second_lattice.st);
  second.advance(true);
  const Sample s = observe(second_lattice.profile, second, memory);
  auto p = [](double a) { return (1.0 - a) / (a * a); };
  const double expected = (p(0.975) - p(0.98)) / (-3 * std::log(0.975 / 0.98));
  EXPECT_NEAR(s.bulk_modulus, expected, 1e-9 * expected);
  // Analytic limit for small steps: B = a/3 dp/da... within the finite-difference error.
  const double a = 0.9775, analytic = -(a / 3) * (-(1 / (a * a)) - 2 * (1 - a) / (a * a * a));
  EXPECT_NEAR(s.bulk_modulus, analytic, 2e-3 * analytic);
}

}  // namespace
}  // namespace jamdem::test
