// The affine step: without contacts, reduced coordinates stay fixed while
// L follows L0 exp(edot t) to round-off, even at the slowest rate.
#include <gtest/gtest.h>

#include <cmath>

#include "src/frame.hpp"
#include "tests/support.hpp"

namespace jamdem::test {
namespace {

TEST(AffineStep, ReducedPositionsFixedAndBoxExactAtXXXXS) {
  const Profile profile = reduced_profile({"protocol.rate=\"XXXXS\""});
  // Eight spheres far apart in a large box: no contacts, at rest.
  std::vector<double> pos;
  for (int i = 0; i < 8; ++i) pos.insert(pos.end(), {0.125 + 0.25 * (i % 2), 0.125 + 0.25 * (i / 2 % 2), 0.125 + 0.5 * (i / 4)});
  State st = hand_built(std::vector<double>(8, 1.0), pos, 40.0, 1.0);
  st.strain_rate = profile.protocol.rate;
  const State start = st;
  Engine engine(profile, st);
  const double dt = engine.dt(), L0 = st.box_length(dt);
  const int steps = 200000;
  engine.run(steps, false);
  for (std::size_t i = 0; i < st.particles.size(); ++i) {
    EXPECT_EQ(st.particles.sx[i], start.particles.sx[st.particles.id[i]]);
    EXPECT_EQ(st.particles.sy[i], start.particles.sy[st.particles.id[i]]);
    EXPECT_EQ(st.particles.sz[i], start.particles.sz[st.particles.id[i]]);
  }
  // The exact L, in long double: independent of the double closed form.
  const long double expected = L0 * std::exp(static_cast<long double>(profile.protocol.rate) / 3 * steps * dt);
  EXPECT_NEAR(static_cast<double>(st.box_length(dt) / expected - 1), 0.0, 4e-16);
  // The strain itself is resolved: about 2e-11 per step at XXXXS, far above round-off.
  EXPECT_LT(st.box_length(dt), L0 * (1 - 1e-6));
}

TEST(AffineStep, ATinyStepAcrossTheBoundaryKeepsTheUnwrappedPosition) {
  // From s = 0 a step of -2^-60 lands at s + 1 = 1 after rounding: the
  // wrapped coordinate is 0 again, so the image must not change either.
  const Profile profile = reduced_profile();
  State st = hand_built({1.0, 1.0}, {0.0, 0.25, 0.25, 0.5, 0.75, 0.75}, 40.0, 1.0);
  st.strain_rate = 0;
  const double step = -0x1p-60;
  st.particles.dsx[0] = step;
  Engine engine(profile, st);
  engine.advance(false);
  const Frame f = frame_of(st.particles, nullptr);
  EXPECT_NEAR(f.position[0][0], step, 0x1p-53);  // unwrapped, in box lengths
  EXPECT_GE(st.particles.sx[st.particles.index_of_id()[0]], 0.0);
  EXPECT_LT(st.particles.sx[st.particles.index_of_id()[0]], 1.0);
}

TEST(AffineStep, BoxLengthCarriesNoAccumulatedRounding) {
  // Multiplying L by exp(edot dt) each step would accumulate ~sqrt(n) eps;
  // L from the step count stays within two roundings of the exact value
  // (in long double) after 1e10 steps.
  State st;
  st.phase_start_box = 20.0;
  st.strain_rate = -1.05e-8;
  st.step = 10'000'000'000;
  const double dt = 0.007;
  using LD = long double;
  const LD exact = 20.0L * std::exp(LD(st.strain_rate) / 3 * LD(dt) * 1e10L);
  EXPECT_NEAR(static_cast<double>(st.box_length(dt) / exact - 1), 0.0, 4e-16);
}

TEST(AffineStep, SinglePrecisionPositionsLoseTheStrainAtXXXS) {
  // The failure reduced coordinates avoid: absolute float positions scaled
  // by exp(edot dt) each step. At XXXS (paper units) edot dt per axis is
  // 2.5e-10, below float's half-ulp (3e-8), so x * (1 + 2.5e-10) rounds back
  // to x: the particles never follow the box.
  const double per_step = -1.05e-7 / 3 * 0.00700689;
  float x = 17.3f;
  const float factor = static_cast<float>(std::exp(per_step));
  for (int k = 0; k < 100000; ++k) x *= factor;
  EXPECT_EQ(x, 17.3f) << "float positions kept the strain after all";
  // Double absolute positions do move, but round every step; jamdem's L from
  // the step count has one rounding in all.
  double xd = 17.3;
  for (int k = 0; k < 100000; ++k) xd *= std::exp(per_step);
  const long double exact = 17.3L * std::exp(static_cast<long double>(per_step) * 100000);
  EXPECT_NE(xd, 17.3);
  State st;
  st.phase_start_box = 17.3;
  st.strain_rate = -1.05e-7;
  st.step = 100000;
  EXPECT_LE(std::abs(st.box_length(0.00700689) - exact), std::abs(xd - exact));
  EXPECT_NEAR(static_cast<double>(st.box_length(0.00700689) / exact - 1), 0.0, 2e-16);
}

}  // namespace
}  // namespace jamdem::test
