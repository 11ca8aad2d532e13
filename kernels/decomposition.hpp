#pragma once
// The threading model: domain decomposition inside one parallel region.
//
// A run's steps go in blocks inside one OpenMP parallel region
// (src/engine.hpp). Its team splits the particles once per neighbour build,
// as a domain-decomposed MPI code splits space: thread t owns a run of
// Morton-consecutive particles, its share, a run of whole windows of the
// sliced lists (kernels/neighbours.hpp). Every pass of a step (the record
// refresh, the forces, the integration, the measurements) works on the
// calling thread's share and nothing else; no work is handed out as threads
// come free. The particles of other shares that a thread's lists name are
// its ghosts; the particles of its share that other threads' lists name are
// its exports. Each step a thread publishes its exports' records, and each
// reads its ghosts from what their owners published
// (kernels/packed_particles.hpp): the ghost exchange of an MPI code, by
// plain copies. A core then writes only data it owns and reads another's
// only from the compact published buffer. Where cores are far apart (a
// cache line moving between them costs hundreds of nanoseconds on the hosts
// of bench/README.md) that decides the speed: handing work out to whichever
// thread came free made two threads slower than one (bench/README.md, step 14).
//
// Which thread computes a particle changes no bit of any result: each
// particle's sums run in its list order whoever computes them.
#include <omp.h>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace jamdem {

// A run of particles [begin, end), as a thread's share of them. It begins
// on a window boundary, or is empty and begins at the end of all particles.
struct ThreadShare {
  std::size_t begin, end;
  std::size_t size() const { return end - begin; }
  // Its blocks (or windows) of `unit` particles, a divisor of the window: [first, last).
  std::size_t first_unit(std::size_t unit) const { return (begin + unit - 1) / unit; }
  std::size_t last_unit(std::size_t unit) const { return (end + unit - 1) / unit; }
};

// The team's decomposition, rebuilt with the neighbour list
// (rebuild_neighbours) for the team that builds it.
struct Decomposition {
  int team = 0;                   // the team it was built for
  std::vector<std::size_t> share;  // thread t owns particles [share[t], share[t + 1])
  std::vector<std::vector<std::uint32_t>> ghosts;   // thread t's ghosts, in the order its lists first name them
  std::vector<std::vector<std::uint32_t>> exports;  // thread t's particles that others' lists name, ascending
  std::vector<std::size_t> export_begin;  // thread t publishes records [export_begin[t], export_begin[t + 1])
  std::vector<std::vector<std::uint32_t>> ghost_record;  // thread t's ghost g is published record ghost_record[t][g]
  std::vector<std::uint32_t> record_of;  // an exported particle's published record (plan_exchange's)

  // The calling thread's share.
  ThreadShare this_thread() const {
    const std::size_t t = static_cast<std::size_t>(omp_get_thread_num());
    return {share[t], share[t + 1]};
  }
  std::size_t published_records() const { return export_begin.back(); }
};

// Share boundaries for `team` threads over n particles in whole windows of
// `window`: equal, unless `busy` gives each thread's compute time since
// `old` was built by the same team; then each new share is in proportion to
// the thread's measured speed (its old share over its busy time), so that a
// slower core gets fewer particles (bench/README.md, step 18).
std::vector<std::size_t> split_shares(std::size_t n, std::size_t team, std::size_t window, const Decomposition& old,
                                      const std::vector<double>* busy);

// Each thread's exports, where they are published and where its ghosts are
// read from, from the shares and ghosts. A team function: each thread
// plans its own part; when it returns, export_begin is complete.
void plan_exchange(std::size_t n, Decomposition& d);

}  // namespace jamdem
