// How each thread's force pass goes (src/force_pass_choice.hpp), on
// synthetic pass times: it takes every kind in turn, keeps the fastest by
// medians, and measures again later. That every kind of pass gives the same
// bits is tests/test_forces.cpp's.
#include <gtest/gtest.h>

#include <array>

#include "src/force_pass_choice.hpp"

namespace jamdem::test {
namespace {

int kind(ForcePass p) { return (p.prefetch ? 1 : 0) + (p.pairs ? 2 : 0); }

// Runs a trial of `kinds` kinds in which a pass of kind k takes seconds[k].
void run_trial(ForcePassChoice& c, int kinds, const std::array<double, 4>& seconds) {
  for (int k = 0; k < ForcePassChoice::kTrial * kinds; ++k) {
    EXPECT_EQ(kind(c.pass()), k % kinds) << "pass " << k << " of the trial";
    c.timed(seconds[static_cast<std::size_t>(kind(c.pass()))]);
  }
}

TEST(ForcePassChoice, KeepsTheFastestKindOfPass) {
  for (int fastest = 0; fastest < 4; ++fastest) {
    ForcePassChoice c(4);
    EXPECT_EQ(kind(c.kept()), 0);  // no trial finished yet
    std::array<double, 4> seconds{1.0e-3, 1.0e-3, 1.0e-3, 1.0e-3};
    seconds[static_cast<std::size_t>(fastest)] = 0.9e-3;
    run_trial(c, 4, seconds);
    EXPECT_EQ(kind(c.kept()), fastest);
    for (int k = 0; k < 1000; ++k) {
      ASSERT_EQ(kind(c.pass()), fastest);
      c.timed(0.9e-3);
    }
  }
  ForcePassChoice two(2);  // a path without pair forces: never asks for them
  run_trial(two, 2, {1.0e-3, 1.1e-3, 0.1e-3, 0.1e-3});
  EXPECT_EQ(kind(two.kept()), 0);
}

TEST(ForcePassChoice, APassThatLostItsCoreDoesNotDecide) {
  // Prefetching 5% faster, but three of its passes took 100 times as long
  // (the thread descheduled): the sums would choose the plain pass, the
  // medians do not.
  ForcePassChoice c(2);
  for (int k = 0; k < 2 * ForcePassChoice::kTrial; ++k) {
    const bool ahead = c.pass().prefetch;
    c.timed(ahead ? (k == 1 || k == 7 || k == 31 ? 0.1 : 0.95e-3) : 1.0e-3);
  }
  EXPECT_TRUE(c.pass().prefetch);
}

TEST(ForcePassChoice, MeasuresAgainAndFollowsTheMachine) {
  ForcePassChoice c(4);
  run_trial(c, 4, {1.0e-3, 1.0e-3, 0.9e-3, 1.0e-3});
  for (std::int64_t k = 0; k + 1 < ForcePassChoice::kRetry; ++k) {
    ASSERT_TRUE(c.pass().pairs) << k;
    c.timed(0.9e-3);
  }
  ASSERT_TRUE(c.pass().pairs);
  c.timed(0.9e-3);  // the kRetry-th pass after the trial: a new trial is due
  for (int k = 0; k < 100; ++k) {  // and waits for the next list build
    ASSERT_EQ(kind(c.pass()), 2) << k;
    c.timed(0.9e-3);
  }
  c.begin_due_trial();
  EXPECT_TRUE(c.kept().pairs);  // until it ends, what the last one kept
  run_trial(c, 4, {1.0e-3, 0.8e-3, 1.0e-3, 1.2e-3});  // now the pair forces outgrow the caches
  EXPECT_TRUE(c.pass().prefetch);
  EXPECT_FALSE(c.pass().pairs);
  c.begin_due_trial();  // none due: nothing begins
  EXPECT_EQ(kind(c.pass()), 1);
}

// The kinds with pair forces pay for their half lists and near half rows:
// their builds' and filters' measured seconds for them, per pass at the
// rate lists were made since the last choice.
TEST(ForcePassChoice, PairForcesPayForTheirLists) {
  const int trial = 4 * ForcePassChoice::kTrial;
  const std::array<double, 4> pairs_faster{1.0e-3, 1.0e-3, 0.9e-3, 0.9e-3};
  for (const double upkeep : {0.2e-3, 0.05e-3}) {  // a pass's worth, dearer and cheaper than the 0.1e-3 they save
    ForcePassChoice c(4);
    c.lists_made(true, true, trial * upkeep / 5);  // the run's first build, and four filters in the trial
    for (int k = 0; k < trial; ++k) {
      if (k == 20 || k == 50 || k == 80 || k == 110) c.lists_made(false, true, trial * upkeep / 5);
      c.timed(pairs_faster[static_cast<std::size_t>(kind(c.pass()))]);
    }
    EXPECT_NEAR(c.pair_upkeep_per_pass(), 0.0, 1e-15) << "counted again after the choice";
    EXPECT_EQ(c.kept().pairs, upkeep < 0.1e-3) << upkeep;
  }
  // Where lists are made rarely, the same cost a build is little a pass:
  // a build every 4096 passes without half lists, then a trial.
  ForcePassChoice c(4);
  c.lists_made(true, true, trial * 0.2e-3);
  run_trial(c, 4, pairs_faster);
  ASSERT_FALSE(c.kept().pairs);
  for (std::int64_t k = 0; k < ForcePassChoice::kRetry; ++k) {
    if (k % 4096 == 0) c.lists_made(true, false, 0.0);
    c.timed(1.0e-3);
  }
  c.lists_made(true, true, trial * 0.2e-3);
  c.begin_due_trial();
  run_trial(c, 4, pairs_faster);
  EXPECT_TRUE(c.kept().pairs);
}

// Lists are built with half lists only while a pass may use them: from the
// first trial, while pair forces are kept, and from a list build at which a
// trial is due until the trial has chosen.
TEST(ForcePassChoice, AsksForHalfListsOnlyWhileAPassMayUseThem) {
  ForcePassChoice c(4);
  EXPECT_TRUE(c.may_use_pairs());  // the first trial
  run_trial(c, 4, {1.0e-3, 0.9e-3, 1.0e-3, 1.0e-3});
  EXPECT_FALSE(c.may_use_pairs());  // prefetching kept, without pair forces
  for (std::int64_t k = 0; k < ForcePassChoice::kRetry; ++k) {
    ASSERT_FALSE(c.pass().pairs);
    c.timed(0.9e-3);
  }
  EXPECT_TRUE(c.may_use_pairs());  // a trial due: the next list needs them
  c.begin_due_trial();
  EXPECT_TRUE(c.may_use_pairs());
  run_trial(c, 4, {1.0e-3, 1.0e-3, 0.8e-3, 1.0e-3});
  EXPECT_TRUE(c.may_use_pairs());  // pair forces kept
  ForcePassChoice two(2);  // a path without pair forces never asks for them
  EXPECT_FALSE(two.may_use_pairs());
}

}  // namespace
}  // namespace jamdem::test
