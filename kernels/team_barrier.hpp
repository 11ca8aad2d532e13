#pragma once
// The barrier that ends a step. An OpenMP barrier costs a futex system call
// each time in GCC's libgomp, even for a team of one, a visible part of a
// step at N = 1000 (bench/README.md, step 17). This one spins on a shared
// counter, costs nothing for one thread, and yields the core once it has
// waited longer than
// a step's usual imbalance (some tens of us), at once where the team has
// more threads than the machine has cores or OMP_WAIT_POLICY is passive:
// there a descheduled team-mate needs the core (ctest -j2 runs tests of
// three threads side by side on two cores).
//
// Ordering: every write a thread made before wait() happens before every
// read any thread makes after it (the arrivals form a release sequence on
// `arrived_`, which the last one acquires before it releases `generation_`).
#include <omp.h>

#include <atomic>
#include <cstdlib>
#include <string_view>
#include <thread>

namespace jamdem {

class TeamBarrier {
 public:
  // Call from every thread of a team of `team` threads.
  void wait(int team) {
    if (team == 1) return;
    static const bool passive = [] {
      const char* policy = std::getenv("OMP_WAIT_POLICY");
      return policy && (std::string_view(policy) == "passive" || std::string_view(policy) == "PASSIVE");
    }();
    static const int cores = omp_get_num_procs();  // a system call in libgomp: once
    const long spins_before_yield = passive || team > cores ? 0 : kSpinsBeforeYield;
    const unsigned generation = generation_.load(std::memory_order_acquire);
    if (arrived_.fetch_add(1, std::memory_order_acq_rel) == team - 1) {
      arrived_.store(0, std::memory_order_relaxed);
      generation_.store(generation + 1, std::memory_order_release);
      return;
    }
    for (long spins = 0; generation_.load(std::memory_order_acquire) == generation; ++spins) {
      if (spins >= spins_before_yield) std::this_thread::yield();
#if defined(__x86_64__)
      __builtin_ia32_pause();  // a spin-wait hint: frees the core's shared resources
#endif
    }
  }

 private:
  static constexpr long kSpinsBeforeYield = 1024;  // some tens of us (bench/README.md, step 17)
  alignas(64) std::atomic<int> arrived_{0};
  alignas(64) std::atomic<unsigned> generation_{0};
};

}  // namespace jamdem
