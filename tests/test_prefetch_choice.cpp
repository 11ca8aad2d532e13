// The force pass's choice whether to prefetch (src/prefetch_choice.hpp), on
// synthetic pass times: it alternates the two, keeps the faster by medians,
// and measures again later. That both kinds of pass give the same bits is
// tests/test_forces.cpp's.
#include <gtest/gtest.h>

#include "src/prefetch_choice.hpp"

namespace jamdem::test {
namespace {

// Runs a trial in which a pass takes `plain` seconds, `ahead` with prefetching.
void run_trial(PrefetchChoice& c, double plain, double ahead) {
  for (int k = 0; k < PrefetchChoice::kTrial; ++k) {
    EXPECT_EQ(c.prefetch(), k % 2 == 1) << "pass " << k << " of the trial";
    c.timed(c.prefetch() ? ahead : plain);
  }
}

TEST(PrefetchChoice, KeepsTheFasterKindOfPass) {
  PrefetchChoice faster_ahead, slower_ahead;
  EXPECT_FALSE(faster_ahead.kept());  // no trial finished yet
  run_trial(faster_ahead, 1.0e-3, 0.9e-3);
  run_trial(slower_ahead, 1.0e-3, 1.1e-3);
  EXPECT_TRUE(faster_ahead.kept());
  EXPECT_FALSE(slower_ahead.kept());
  for (int k = 0; k < 1000; ++k) {
    ASSERT_TRUE(faster_ahead.prefetch());
    ASSERT_FALSE(slower_ahead.prefetch());
    faster_ahead.timed(0.9e-3);
    slower_ahead.timed(1.0e-3);
  }
}

TEST(PrefetchChoice, APassThatLostItsCoreDoesNotDecide) {
  // Prefetching 5% faster, but three of its passes took 100 times as long
  // (the thread descheduled): the sums would choose the plain pass, the
  // medians do not.
  PrefetchChoice c;
  for (int k = 0; k < PrefetchChoice::kTrial; ++k) {
    const bool ahead = c.prefetch();
    c.timed(ahead ? (k == 1 || k == 7 || k == 31 ? 0.1 : 0.95e-3) : 1.0e-3);
  }
  EXPECT_TRUE(c.prefetch());
}

TEST(PrefetchChoice, MeasuresAgainAndFollowsTheMachine) {
  PrefetchChoice c;
  run_trial(c, 1.0e-3, 0.9e-3);
  for (std::int64_t k = 0; k + 1 < PrefetchChoice::kRetry; ++k) {
    ASSERT_TRUE(c.prefetch()) << k;
    c.timed(0.9e-3);
  }
  ASSERT_TRUE(c.prefetch());
  c.timed(0.9e-3);  // the kRetry-th pass after the trial: a new trial starts
  EXPECT_TRUE(c.kept());         // until it ends, what the last one kept
  run_trial(c, 1.0e-3, 1.2e-3);  // now the records fit: plain is faster
  EXPECT_FALSE(c.prefetch());
}

}  // namespace
}  // namespace jamdem::test
