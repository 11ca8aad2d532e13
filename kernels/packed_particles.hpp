#pragma once
// The force pass's inputs: one 64-byte record per particle (reduced
// position, diameter, reduced displacement over the last step, one spare),
// so that a neighbour costs one cache line and one load instead of seven
// scattered loads (bench/README.md, step 9).
//
// Each thread has its own record array: first the particles of its share
// (NeighbourList::share), in memory order, then "ghosts", the other
// threads' particles that its lists name (NeighbourList::ghosts). Each force
// pass first copies all of them afresh from the particle arrays, so the
// force loop reads only lines its own core has just written and no other
// core touches: on this project's host, two threads reading one shared
// array, which the integration had rewritten, ran the force loop at half
// speed; copying the ghosts from their owners' records was as slow, and
// letting the integration write the share's records made two threads 5-9%
// slower (bench/README.md, step 15). It is the ghost-atom exchange of a
// domain-decomposed MPI code, done by plain copies.
#include <vector>

#include "kernels/neighbours.hpp"
#include "kernels/particles.hpp"

namespace jamdem {

struct PackedParticles {
  enum Field { kSx, kSy, kSz, kDiameter, kDsx, kDsy, kDsz, kFields = 8 };
  std::vector<AlignedVector<double>> local;  // thread t's records: its share, then its ghosts

  // Size each thread's records for `list`, which this team built. A team
  // function; it ends with the team in step.
  void resize(const NeighbourList& list);
  // Copy the calling thread's share and ghosts from p into its records.
  // Reads p's arrays, writes only the thread's own records: no barrier.
  void refresh(const Particles& p, const NeighbourList& list);
  // The calling thread's records, indexed as its sliced list entries are.
  const double* records() const { return local[static_cast<std::size_t>(omp_get_thread_num())].data(); }
};

}  // namespace jamdem
