#pragma once
// The candidates of a neighbour build's distance test (kernels/neighbours.cpp,
// kernels/neighbour_range.cpp): the particles of the 27 cells around a cell,
// copied once into arrays that the test reads in order for each particle of
// the cell. (Reading them through an index array cost a gather per
// candidate and particle: half of a build at N = 27000, bench/README.md.)
#include <cstdint>
#include <vector>

#include "kernels/particles.hpp"

namespace jamdem {

struct Candidates {
  // Entries [0, count): reduced positions, diameters, and the key
  // id << 32 | index, so that sorting a particle's keys sorts its list by id.
  AlignedVector<double> sx, sy, sz, diameter;
  AlignedVector<std::uint64_t> key;
  std::size_t count = 0;

  // Particles [begin, end) of p as the next candidates.
  void add_run(const Particles& p, std::uint32_t begin, std::uint32_t end) {
    const std::size_t at = count;
    count += end - begin;
    if (count > key.size()) {  // grows only: no refill at every cell
      for (auto* a : {&sx, &sy, &sz, &diameter}) a->resize(count);
      key.resize(count);
    }
    // One loop for all five: a run holds a cell's half dozen particles, and
    // a std::copy per field made a memmove call of 50 bytes each (a third
    // of the build at N = 27000).
    for (std::uint32_t j = begin, k = static_cast<std::uint32_t>(at); j < end; ++j, ++k) {
      sx[k] = p.sx[j], sy[k] = p.sy[j], sz[k] = p.sz[j], diameter[k] = p.diameter[j];
      key[k] = std::uint64_t{p.id[j]} << 32 | j;
    }
  }
};

// found[k]: the index of the k-th of `count` keys in id order (by
// std::sort, in the baseline engine: for long lists; an ISA path's
// library must not define std::sort's code, kernels/isa_kernels.hpp).
void sort_by_id(std::uint64_t* keys, std::size_t count, std::uint32_t* found);

}  // namespace jamdem
