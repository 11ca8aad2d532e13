#pragma once
// Periodic cell grid over the unit cube of reduced coordinates, with the cells
// ranked in Morton (Z-) order, and the particle order that sorts particles by
// the Morton rank of their cell (ties broken by id, so the order is a function
// of positions and ids alone, whatever order the particles were in before:
// a resumed run rebuilds exactly the order an uninterrupted one has).
#include <algorithm>
#include <cstdint>
#include <vector>

#include "kernels/particles.hpp"

namespace jamdem {

struct CellGrid {
  int n = 0;                              // cells per axis
  std::vector<std::uint32_t> morton_rank;  // linear cell index (x fastest) -> rank
  std::vector<std::uint32_t> cell_start;   // rank -> first particle (size n^3 + 1)
  // The reorder's (kernels/neighbours.cpp): the particles' Morton order,
  // and the arrays they are moved into, kept from build to build.
  std::vector<std::uint32_t> order;
  Particles reordered;

  // Cells per axis so that a cell is at least `range` wide in a box of side L.
  static int cells_per_axis(double L, double range);
  // (Re)compute the Morton ranks when the grid size changes.
  void resize(int cells);
  // s is in [0, 1) (the integration wraps it); clamping before the
  // conversion guards the rounding of s * n at 1, and keeps any other value,
  // negative, huge or NaN (max(0, NaN) is 0), from indexing outside the grid.
  int cell_of(double s) const { return static_cast<int>(std::min(std::max(0.0, s * n), n - 1.0)); }
  std::uint32_t rank_of(double sx, double sy, double sz) const {
    return morton_rank[(static_cast<std::size_t>(cell_of(sz)) * n + cell_of(sy)) * n + cell_of(sx)];
  }
};

// Interleave the low 10 bits of x, y, z (x in the lowest bit).
std::uint32_t morton_key(std::uint32_t x, std::uint32_t y, std::uint32_t z);

// The permutation that sorts particles by (cell rank, id).
std::vector<std::uint32_t> morton_order(const Particles& p, const CellGrid& grid);

// Fill grid.cell_start for particles already sorted by cell rank.
void fill_cell_starts(const Particles& p, CellGrid& grid);

}  // namespace jamdem
