#pragma once
// How a thread's force pass goes (kernels/contact_forces.hpp, ForcePass):
// whether it prefetches its neighbours' records, and whether it computes
// each pair once (kernels/block_forces.hpp, "Pair forces"). On Zen 1 the
// prefetches made the AVX2 pass 15% faster where a thread's records outgrow
// its L2 (N = 27000 and more) and about as much slower where they fit
// (N = 3375), and pair forces the reverse: 20% faster at N = 3375, slower
// at 27000, where the pair forces outgrow the caches. On Zen 5 pair forces
// made the AVX2 pass 10% faster at both sizes and the AVX-512 pass 5-12%
// slower; prefetching made the AVX-512 pass 4-12% slower, the AVX2 one 3%
// slower at N = 3375 and 4-5% faster at 27000 (bench/README.md, step 21).
// Where the lines lie depends on the host's caches and the thread's share,
// so each thread measures instead of guessing. It cycles through the kinds
// of pass for kTrial passes of each, keeps the one whose median time was
// shortest (a pair kind's with its lists' upkeep, below), and tries again
// every kRetry passes, since the shares, the lists and the machine's load
// change in a run. Taking the kinds in turn compares them under the same
// conditions; medians ignore a pass the thread lost its core in. No bit depends on the choice, and each thread
// chooses for itself: a thread reads only the pair forces it wrote.
//
// Pair forces need half lists, which make a list build 1.4-1.7x as dear,
// and their near rows, which make a filter 1.8x as dear (bench/README.md,
// "Half lists only where a pass may use them", step 26): a list
// is built with them only while some
// thread may run a pass with pair forces (may_use_pairs). So a trial due
// waits for the next list build (begin_due_trial), and runs on a list that
// has them. And the kinds with pair forces are charged that upkeep: the
// seconds each build and filter spent on it, where they made them
// (lists_made), times the builds and filters per pass since the last
// choice; where lists are made every few dozen steps it can outweigh the
// faster pass.
#include <algorithm>
#include <array>
#include <cstdint>

#include "kernels/contact_forces.hpp"

namespace jamdem {

class ForcePassChoice {
 public:
  // kinds: 2 (prefetching or not), or 4 (each also with pair forces, the default).
  explicit ForcePassChoice(int kinds = kMaxKinds) : kinds_(std::clamp(kinds, 1, kMaxKinds)) {}
  // How the next pass goes.
  ForcePass pass() const { return kind(in_trial() ? trial_ % kinds_ : chosen_); }
  // What the last finished trial kept (full lists, no prefetching, before the first).
  ForcePass kept() const { return kind(chosen_); }
  // Whether a pass with pair forces may come before the next list build:
  // in a trial, one due, or pair forces kept.
  bool may_use_pairs() const { return kinds_ == 4 && (in_trial() || due_ || kept().pairs); }
  // At a list build: the trial due, if any, begins.
  void begin_due_trial() {
    if (due_) trial_ = 0, due_ = false, since_trial_ = 0;
  }
  // A list build (or else a filter of near rows) before the next pass, and
  // whether it made what pair forces need (pairs), in `seconds` of this thread's.
  void lists_made(bool build, bool pairs, double seconds) {
    Upkeep& u = build ? builds_ : filters_;
    ++u.since_choice;
    if (pairs) u.seconds += seconds, ++u.measured;
  }
  // The seconds the pass just run took, as pass() said.
  void timed(double seconds) {
    ++passes_since_choice_;
    if (in_trial()) {
      seconds_[static_cast<std::size_t>(trial_ % kinds_)][static_cast<std::size_t>(trial_ / kinds_)] = seconds;
      if (++trial_ == kTrial * kinds_) choose();
      return;
    }
    if (++since_trial_ >= kRetry) due_ = true, since_trial_ = 0;
  }
  // What pair forces' lists cost a pass, as measured: each build's and
  // filter's mean seconds for them, times their number per pass since the last choice.
  double pair_upkeep_per_pass() const {
    const double passes = static_cast<double>(std::max<std::int64_t>(passes_since_choice_, 1));
    return builds_.per_pass(passes) + filters_.per_pass(passes);
  }
  static constexpr int kTrial = 32;                 // passes of each kind a trial
  static constexpr std::int64_t kRetry = 1 << 14;   // passes between trials
  static constexpr int kMaxKinds = 4;

 private:
  using Times = std::array<double, kTrial>;
  struct Upkeep {  // of builds, or of filters
    double seconds = 0;            // spent on what pair forces need, over `measured` of them
    std::int64_t measured = 0;
    std::int64_t since_choice = 0;  // all of them, since the last choice
    double per_pass(double passes) const {
      return measured ? seconds / static_cast<double>(measured) * static_cast<double>(since_choice) / passes : 0.0;
    }
  };
  bool in_trial() const { return trial_ < kTrial * kinds_; }
  // The fastest kind by medians, the pair kinds with their upkeep.
  void choose() {
    const double upkeep = pair_upkeep_per_pass();
    const auto cost = [&](int k) {
      return median(seconds_[static_cast<std::size_t>(k)]) + (kind(k).pairs ? upkeep : 0.0);
    };
    chosen_ = 0;
    for (int k = 1; k < kinds_; ++k)
      if (cost(k) < cost(chosen_)) chosen_ = k;
    builds_.since_choice = filters_.since_choice = passes_since_choice_ = 0;
  }
  static ForcePass kind(int k) { return {.prefetch = (k & 1) != 0, .pairs = (k & 2) != 0}; }
  static double median(Times t) {
    std::nth_element(t.begin(), t.begin() + t.size() / 2, t.end());
    return t[t.size() / 2];
  }
  int kinds_;
  int trial_ = 0;
  int chosen_ = 0;
  bool due_ = false;  // kRetry passes since the last trial: one begins at the next list build
  std::int64_t since_trial_ = 0;
  std::array<Times, kMaxKinds> seconds_{};
  Upkeep builds_, filters_;
  std::int64_t passes_since_choice_ = 0;
};

}  // namespace jamdem
