#pragma once
// Chooses the number of OpenMP threads while a run goes. On a machine shared
// with other jobs, a thread that loses its core stalls every barrier of the
// step (one per step): two threads with one core taken run 2-4 times slower
// than one thread alone. Because results do not depend on the thread count
// (bit for bit), the count can follow the machine: every `probe_every`
// windows, or at once when the rate falls below `drop` of what the current
// count achieved, it tries a neighbouring count for one window and keeps
// whichever was faster. Off when the user fixes --threads.
#include <cstdint>
#include <vector>

namespace jamdem {

class ThreadTuner {
 public:
  ThreadTuner(int max_threads, int probe_every = 30, double drop = 0.6);
  // A finished window of wall time at the current count, with its rate
  // (steps per second). Returns the count to use from now on.
  int update(double rate);
  int threads() const { return current_; }

 private:
  int max_, probe_every_;
  double drop_;
  int current_, settled_;         // in use now; the count a probe returns to
  bool probing_ = false;
  bool probe_down_ = true;        // alternate the direction of probes
  int windows_since_probe_ = 0;
  std::vector<double> rate_;      // last rate seen at each count (index = threads)
};

}  // namespace jamdem
