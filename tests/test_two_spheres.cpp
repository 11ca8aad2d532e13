// Two-sphere collisions against the analytic results of SPEC section 3.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "tests/support.hpp"

namespace jamdem::test {
namespace {

struct Measured {
  double contact_time;
  double restitution;
};

// Head-on collision of spheres d1, d2 at dt = t_c(smallest pair) * dt_over_tc,
// the contact starting a fraction `phase` of a step later than at phase 0.
Measured collide(double d1, double d2, double dt_over_tc, double phase) {
  const Profile profile = reduced_profile({"numerics.dt_over_tc=" + std::to_string(dt_over_tc)});
  const double L = 10;
  const double sigma = 0.5 * (d1 + d2);
  const double u = 0.01 * sigma;  // speed of sphere 1; sphere 2 moves so that momentum is zero
  const double dt = dt_over_tc * collision(profile.scene.material, d1, d1).contact_time;
  const double m1 = sphere_mass(1.0, d1), m2 = sphere_mass(1.0, d2);
  const double gap = 0.1 * sigma + 0.5 * phase * u * (1 + m1 / m2) * dt;
  State st = hand_built({d1, d2}, {0.5 - (0.5 * sigma + gap) / L, 0.5, 0.5, 0.5 + (0.5 * sigma + gap) / L, 0.5, 0.5},
                        L, 1.0);
  Engine engine(profile, st);
  st.particles.dsx[0] = u * dt / L;
  st.particles.dsx[1] = -u * m1 / m2 * dt / L;
  auto relative_velocity = [&] { return L * (st.particles.dsx[0] - st.particles.dsx[1]) / dt; };
  auto overlap = [&] {
    const Particles& p = st.particles;
    const std::size_t a = p.id[0] == 0 ? 0 : 1, b = 1 - a;
    return sigma - L * std::abs(minimum_image(p.sx[a] - p.sx[b]));
  };
  const double v_before = std::abs(relative_velocity());
  double t_start = -1, t_end = -1, previous = overlap();
  for (int n = 1; n < 1000000 && t_end < 0; ++n) {
    engine.advance(false);
    const double now = overlap();
    const double t = n * dt;
    // Linear interpolation of the zero crossings of the overlap.
    if (previous <= 0 && now > 0) t_start = t - dt * now / (now - previous);
    if (previous > 0 && now <= 0 && t_start >= 0) t_end = t - dt * now / (now - previous);
    previous = now;
  }
  engine.advance(false);  // one more step: ds is then the free flight after contact
  return {t_end - t_start, std::abs(relative_velocity()) / v_before};
}

TEST(TwoSpheres, AnalyticValuesOfTheSpec) {
  Material m{1.0, 1.0, 0.025, 0.0};
  const Collision small = collision(m, 2.0 / 3, 2.0 / 3), mixed = collision(m, 2.0 / 3, 4.0 / 3);
  EXPECT_NEAR(small.reduced_mass, 0.07757, 1e-5);
  EXPECT_NEAR(small.contact_time, 0.8759, 1e-4);
  EXPECT_NEAR(small.restitution, 0.8684, 1e-4);
  EXPECT_NEAR(mixed.reduced_mass, 0.1379, 1e-4);
  EXPECT_NEAR(mixed.contact_time, 1.1673, 1e-4);
  EXPECT_NEAR(mixed.restitution, 0.8996, 1e-4);
}

class TwoSpheresAt : public ::testing::TestWithParam<std::pair<double, double>> {};

// The dashpot on the half-step velocity is a first-order error (README,
// Numerics): t_c shortened by 0.16% at t_c/50, the restitution off by at
// most 0.03%, both vanishing with dt. The observed order of t_c's error,
// log2(e(dt) / e(dt/2)), must be 1: an error that does not shrink with dt,
// or one of second order (the dashpot's velocity changed), fails.
TEST_P(TwoSpheresAt, ContactTimeAndRestitutionConvergeAtFirstOrderInDt) {
  const auto [d1, d2] = GetParam();
  const Collision exact = collision(Material{1.0, 1.0, 0.025, 0.0}, d1, d2);
  std::vector<double> tc_error, r_error;
  for (double dt_over_tc : {1.0 / 50, 1.0 / 100, 1.0 / 200}) {
    // Average over where in a step the contact starts: a single collision's
    // error also depends on that phase, which aliases the convergence.
    Measured m{0, 0};
    constexpr int kPhases = 8;
    for (int k = 0; k < kPhases; ++k) {
      const Measured one = collide(d1, d2, dt_over_tc, (k + 0.5) / kPhases);
      m.contact_time += one.contact_time / kPhases;
      m.restitution += one.restitution / kPhases;
    }
    tc_error.push_back(m.contact_time / exact.contact_time - 1);
    r_error.push_back(m.restitution / exact.restitution - 1);
    std::printf("dt = t_c / %.0f: t_c error %+.5f%%, restitution error %+.5f%%\n", 1 / dt_over_tc,
                100 * tc_error.back(), 100 * r_error.back());
  }
  // Shortened: by 0.16% for the equal pair, 0.09% for the mixed one (whose
  // own t_c is longer than the dt's), at t_c / 50.
  EXPECT_LT(tc_error[0], -0.0005);
  EXPECT_GT(tc_error[0], -0.0020);
  for (std::size_t k = 0; k + 1 < tc_error.size(); ++k) {
    // Measured 1.04-1.08; the restitution's error is too small to give a clean order.
    EXPECT_NEAR(std::log2(tc_error[k] / tc_error[k + 1]), 1.0, 0.15) << "t_c, halving dt from t_c / " << (50 << k);
    EXPECT_LT(std::abs(r_error[k + 1]), std::abs(r_error[k])) << "restitution, halving dt from t_c / " << (50 << k);
  }
  EXPECT_LT(std::abs(r_error[0]), 0.0003);
}

INSTANTIATE_TEST_SUITE_P(Pairs, TwoSpheresAt,
                         ::testing::Values(std::pair{2.0 / 3, 2.0 / 3}, std::pair{2.0 / 3, 4.0 / 3}));

}  // namespace
}  // namespace jamdem::test
