// The thread tuner's decisions on synthetic rates.
#include <gtest/gtest.h>

#include "src/thread_tuner.hpp"

namespace jamdem::test {
namespace {

TEST(ThreadTuner, DropsAThreadWhenTheMachineIsShared) {
  ThreadTuner t(2, 30);
  EXPECT_EQ(t.update(2.0e4), 2);   // steady at 2 threads
  EXPECT_EQ(t.update(0.5e4), 1);   // slowed to a quarter: probe 1 thread
  EXPECT_EQ(t.update(1.3e4), 1);   // one thread is faster now: keep it
  for (int k = 0; k < 29; ++k) EXPECT_EQ(t.update(1.3e4), 1);
  EXPECT_EQ(t.update(1.3e4), 2);   // periodic probe back up
  EXPECT_EQ(t.update(2.1e4), 2);   // the other job ended: 2 threads win
}

TEST(ThreadTuner, KeepsTheCountWhenAProbeLoses) {
  ThreadTuner t(2, 3);
  EXPECT_EQ(t.update(2e4), 2);
  EXPECT_EQ(t.update(2e4), 2);
  EXPECT_EQ(t.update(2e4), 1);  // periodic probe
  EXPECT_EQ(t.update(1e4), 2);  // slower: back to 2
  EXPECT_EQ(t.update(2e4), 2);
}

TEST(ThreadTuner, OneCoreNeverChanges) {
  ThreadTuner t(1, 1);
  for (int k = 0; k < 10; ++k) EXPECT_EQ(t.update(k % 2 ? 1e3 : 1e5), 1);
}

}  // namespace
}  // namespace jamdem::test
