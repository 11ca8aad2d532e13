#pragma once
// Whether a thread's force pass prefetches its neighbours' records
// (kernels/block_forces.hpp). On Zen 1 the prefetches made the pass 15%
// faster where a thread's records outgrow its L2 (N = 27000 and more) and
// about as much slower where they fit (N = 3375): where the line lies
// depends on the host's caches and the thread's share, so each thread
// measures instead of guessing. It alternates the two kinds of pass for
// kTrial passes, keeps the one whose median time was shorter, and tries
// again every kRetry passes, since the shares, the lists and the machine's
// load change in a run. Alternating pass by pass compares the two under
// the same conditions; medians ignore a pass the thread lost its core in.
// No bit depends on the choice.
#include <algorithm>
#include <array>
#include <cstdint>

namespace jamdem {

class PrefetchChoice {
 public:
  // Whether the next pass prefetches.
  bool prefetch() const { return trial_ < kTrial ? trial_ % 2 == 1 : chosen_; }
  // Whether the last finished trial kept prefetching (false before the first).
  bool kept() const { return chosen_; }
  // The seconds the pass just run took, with prefetch() as it was.
  void timed(double seconds) {
    if (trial_ < kTrial) {
      seconds_[trial_ % 2][trial_ / 2] = seconds;
      if (++trial_ == kTrial) chosen_ = median(seconds_[1]) < median(seconds_[0]);
      return;
    }
    if (++since_trial_ >= kRetry) trial_ = 0, since_trial_ = 0;
  }
  static constexpr int kTrial = 64;                 // passes, half of each kind
  static constexpr std::int64_t kRetry = 1 << 14;   // passes between trials

 private:
  using Times = std::array<double, kTrial / 2>;
  static double median(Times t) {
    std::nth_element(t.begin(), t.begin() + t.size() / 2, t.end());
    return t[t.size() / 2];
  }
  int trial_ = 0;
  bool chosen_ = false;
  std::int64_t since_trial_ = 0;
  std::array<Times, 2> seconds_{};
};

}  // namespace jamdem
