// The per-pass timers of `jamdem bench --phases` (Engine::time_passes): every
// pass of every step on every thread is counted, the passes add up to the
// stepping's wall time, and timing changes no bit. And the run's setup that
// jamdem bench leaves out of its rate (Engine::setup_seconds): the first
// list build, and only it.
#include <gtest/gtest.h>
#include <omp.h>

#include <chrono>

#include "src/prepare.hpp"
#include "tests/support.hpp"

namespace jamdem::test {
namespace {

TEST(PassTiming, ThePassesOfEveryThreadAddUpToTheSteppingAndChangeNoBit) {
  const Profile p = parse_profile("[scene]\nparticles = 500\nseed = 2\n", "<timing>");  // a gas at phi 0.3, colliding
  State timed = prepare(p), plain = prepare(p);
  const int before = omp_get_max_threads();
  omp_set_num_threads(2);
  Engine a(p, timed), b(p, plain);
  a.time_passes(true);
  EXPECT_EQ(a.setup_seconds(), 0) << "no list built yet";
  const auto start = std::chrono::steady_clock::now();
  a.run(2000, true);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  b.run(2000, true);
  omp_set_num_threads(before);
  const std::vector<PassSeconds> passes = a.pass_seconds();
  ASSERT_GE(passes.size(), 2u);
  const double setup = a.setup_seconds();
  EXPECT_GT(setup, 0);
  EXPECT_LE(setup, passes[0].neighbours) << "the first build is one of the builds";
  EXPECT_LT(setup, 0.5 * wall) << "of 2000 steps";
  for (std::size_t t = 0; t < 2; ++t) {
    EXPECT_GT(passes[t].neighbours, 0) << "thread " << t << ": the first step builds the lists";
    EXPECT_GT(passes[t].forces, 0) << "thread " << t;
    EXPECT_GT(passes[t].integration, 0) << "thread " << t;
    // Each thread's passes cover its steps, from the first clock read to the
    // last: within the stepping's wall time, and most of it.
    EXPECT_LE(passes[t].total(), wall) << "thread " << t;
    EXPECT_GT(passes[t].total(), 0.5 * wall) << "thread " << t;
  }
  for (const PassSeconds& q : b.pass_seconds()) EXPECT_EQ(q.total(), 0) << "untimed, nothing is counted";
  for (std::size_t i = 0; i < timed.particles.size(); ++i) {
    ASSERT_EQ(timed.particles.sx[i], plain.particles.sx[i]) << "particle " << i;
    ASSERT_EQ(timed.particles.dsx[i], plain.particles.dsx[i]) << "particle " << i;
  }
  omp_set_num_threads(2);
  a.run(2000, false);  // builds again
  omp_set_num_threads(before);
  EXPECT_GT(a.neighbours().builds, 2);
  EXPECT_EQ(a.setup_seconds(), setup) << "only the first build is the setup";
}

}  // namespace
}  // namespace jamdem::test
