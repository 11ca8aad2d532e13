// Conservation laws: momentum with contact damping under compression, and
// energy without damping at a fixed box, bounded as Verlet allows.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "src/observables.hpp"
#include "src/prepare.hpp"
#include "tests/support.hpp"

namespace jamdem::test {
namespace {

TEST(Conservation, MomentumStaysAtRoundOff) {
  const Profile profile = reduced_profile({"scene.particles=300"});  // gamma_b = 0
  State st = prepare(profile);
  Engine engine(profile, st);
  compress_to(engine, st, 0.64, -0.02);  // through many damped collisions
  const Particles& p = st.particles;
  double px = 0, py = 0, pz = 0, scale = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    px += p.dsx[i] / p.inv_mass[i];
    py += p.dsy[i] / p.inv_mass[i];
    pz += p.dsz[i] / p.inv_mass[i];
    scale += std::sqrt(p.dsx[i] * p.dsx[i] + p.dsy[i] * p.dsy[i] + p.dsz[i] * p.dsz[i]) / p.inv_mass[i];
  }
  EXPECT_GT(st.step, 1000);
  EXPECT_LT(std::abs(px) + std::abs(py) + std::abs(pz), 1e-12 * scale);
}

TEST(Conservation, ARattlerComesToRestWithoutEverHoldingASubnormal) {
  // Without contacts the background damping takes ds to keep^n ds: left
  // alone it would pass through the subnormal range and linger there (issue
  // 15); the integration sets it to exactly 0 first.
  const Profile profile = reduced_profile({"contact.background_viscosity=1.0"});  // keep = 0.94
  State st = hand_built({1.0, 1.0}, {0.25, 0.25, 0.25, 0.75, 0.75, 0.75}, 40.0, 1.0);
  st.strain_rate = 0;
  Particles& p = st.particles;
  p.dsx[0] = 1e-3, p.dsy[0] = -2e-4, p.dsz[0] = 3e-9;
  p.dsx[1] = -1e-5;
  Engine engine(profile, st);
  const auto at_rest = [&] {
    for (auto* a : {&p.dsx, &p.dsy, &p.dsz})
      for (double v : *a)
        if (v != 0) return false;
    return true;
  };
  int steps = 0;
  for (; steps < 50000 && !at_rest(); ++steps) {
    engine.advance(true);
    const Velocities& v = engine.velocities();
    const AlignedVector<double>* held[] = {&p.sx, &p.sy, &p.sz, &p.dsx, &p.dsy, &p.dsz, &v.x, &v.y, &v.z};
    for (const auto* a : held)
      for (double x : *a) ASSERT_NE(std::fpclassify(x), FP_SUBNORMAL) << "step " << steps;
  }
  EXPECT_TRUE(at_rest()) << "after " << steps << " steps";
  EXPECT_GT(steps, 1000);  // it did decay, over 150 decades
}

// Total energy E_k + E_p of an undamped packing at a fixed box, over time.
std::vector<double> energy_trace(double dt_over_tc, double duration_in_tc) {
  const Profile compress = reduced_profile({"scene.particles=300", "scene.seed=3"});
  State st = prepare(compress);
  {
    Engine engine(compress, st);
    compress_to(engine, st, 0.68, -0.05);  // jammed: every particle in contact
  }
  const Profile profile = reduced_profile({"scene.particles=300", "scene.seed=3", "contact.viscosity=0.0",
                                           "numerics.dt_over_tc=" + std::to_string(dt_over_tc)});
  // Carry the same velocities to the new dt: ds scales with dt.
  const double ratio = profile.dt() / compress.dt();
  for (auto* a : {&st.particles.dsx, &st.particles.dsy, &st.particles.dsz})
    for (double& v : *a) v *= ratio;
  strain_from_now(st, compress.dt(), 0);
  Engine engine(profile, st);
  SeriesMemory memory;
  std::vector<double> energy;
  const int steps = static_cast<int>(duration_in_tc / dt_over_tc);
  for (int k = 0; k < steps; ++k) {
    engine.advance(true);
    const Sample s = observe(profile, engine, memory);
    energy.push_back(s.kinetic_energy + s.potential_energy);
  }
  return energy;
}

double largest_relative_deviation(const std::vector<double>& e) {
  double worst = 0;
  for (double v : e) worst = std::max(worst, std::abs(v / e.front() - 1));
  return worst;
}

TEST(Conservation, EnergyWithoutDampingStaysWithinTheVerletBound) {
  // Verlet's energy error is bounded, not drifting: for a mode of frequency
  // omega it oscillates with relative amplitude (omega dt)^2 / 4. The stiffest
  // mode of a packing has omega <= sqrt(12) omega_pair (material.hpp), and
  // omega_pair dt = pi dt / t_c, so |dE / E| <= 12 (pi dt/t_c)^2 / 4.
  const std::vector<double> coarse = energy_trace(1.0 / 50, 200);
  const std::vector<double> fine = energy_trace(1.0 / 100, 200);
  const double bound = 12 * std::pow(std::numbers::pi / 50, 2) / 4;
  EXPECT_LT(largest_relative_deviation(coarse), bound);
  // Second order: halving dt divides the deviation by about four.
  EXPECT_LT(largest_relative_deviation(fine), largest_relative_deviation(coarse) / 2.5);
  // And no drift: the last tenth averages within the bound's tenth of the first.
  double first = 0, last = 0;
  const std::size_t tenth = coarse.size() / 10;
  for (std::size_t k = 0; k < tenth; ++k) {
    first += coarse[k] / tenth;
    last += coarse[coarse.size() - 1 - k] / tenth;
  }
  EXPECT_LT(std::abs(last / first - 1), bound / 10);
}

}  // namespace
}  // namespace jamdem::test
