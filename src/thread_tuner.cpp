#include "src/thread_tuner.hpp"

#include <algorithm>

namespace jamdem {

ThreadTuner::ThreadTuner(int max_threads, int probe_every, double drop)
    : max_(std::max(1, max_threads)), probe_every_(probe_every), drop_(drop), current_(max_), settled_(max_),
      rate_(static_cast<std::size_t>(max_) + 1, 0.0) {}

int ThreadTuner::update(double rate) {
  if (max_ == 1) return current_;
  if (probing_) {
    probing_ = false;
    rate_[current_] = rate;
    if (rate <= rate_[settled_]) current_ = settled_;  // the probe lost: go back
    settled_ = current_;
    windows_since_probe_ = 0;
    return current_;
  }
  const double before = rate_[current_];
  rate_[current_] = rate;
  const bool slowed = before > 0 && rate < drop_ * before;
  if (++windows_since_probe_ < probe_every_ && !slowed) return current_;
  // Probe a neighbouring count; after a slowdown, fewer threads first.
  const bool down = (slowed || probe_down_) ? current_ > 1 : current_ == max_;
  probe_down_ = !probe_down_;
  settled_ = current_;
  current_ = down ? current_ - 1 : current_ + 1;
  probing_ = true;
  return current_;
}

}  // namespace jamdem
