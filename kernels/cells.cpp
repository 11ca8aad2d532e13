#include "kernels/cells.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace jamdem {

int CellGrid::cells_per_axis(double L, double range) {
  return std::max(1, static_cast<int>(std::floor(L / range)));
}

static std::uint32_t spread_bits(std::uint32_t v) {
  v &= 0x3ff;
  v = (v | (v << 16)) & 0x030000ff;
  v = (v | (v << 8)) & 0x0300f00f;
  v = (v | (v << 4)) & 0x030c30c3;
  v = (v | (v << 2)) & 0x09249249;
  return v;
}

std::uint32_t morton_key(std::uint32_t x, std::uint32_t y, std::uint32_t z) {
  return spread_bits(x) | (spread_bits(y) << 1) | (spread_bits(z) << 2);
}

// The inverse of spread_bits: every third bit of v, from the lowest.
static std::uint32_t compact_bits(std::uint32_t v) {
  v &= 0x09249249;
  v = (v | (v >> 2)) & 0x030c30c3;
  v = (v | (v >> 4)) & 0x0300f00f;
  v = (v | (v >> 8)) & 0x030000ff;
  v = (v | (v >> 16)) & 0x3ff;
  return v;
}

void CellGrid::resize(int cells) {
  if (cells == n) return;
  n = cells;
  const std::uint32_t g = static_cast<std::uint32_t>(n);
  // The ranks in key order: walk the keys of the smallest power-of-two cube
  // that holds the grid, in order, and number the cells inside. (Sorting
  // the cells by key cost 0.3 ms at 16^3 cells, paid at every build whose
  // skin changed the grid.)
  std::uint32_t side = 1;
  while (side < g) side *= 2;
  morton_rank.assign(static_cast<std::size_t>(g) * g * g, 0);
  std::uint32_t rank = 0;
  for (std::uint32_t key = 0; key < side * side * side; ++key) {
    const std::uint32_t x = compact_bits(key), y = compact_bits(key >> 1), z = compact_bits(key >> 2);
    if (x < g && y < g && z < g) morton_rank[(static_cast<std::size_t>(z) * g + y) * g + x] = rank++;
  }
  cell_start.assign(morton_rank.size() + 1, 0);
}

std::vector<std::uint32_t> morton_order(const Particles& p, const CellGrid& grid) {
  // A counting sort by cell rank, then each cell's few particles by id: O(N)
  // on the one thread that runs it, where a comparison sort of (rank, id)
  // keys made the whole reorder 1.4x slower at N = 27000 (bench/README.md,
  // step 20).
  const std::size_t n = p.size();
  std::vector<std::uint32_t> rank(n), start(grid.cell_start.size(), 0), order(n);
  for (std::size_t i = 0; i < n; ++i) ++start[(rank[i] = grid.rank_of(p.sx[i], p.sy[i], p.sz[i])) + 1];
  std::partial_sum(start.begin(), start.end(), start.begin());
  for (std::size_t i = 0; i < n; ++i) order[start[rank[i]]++] = static_cast<std::uint32_t>(i);
  // start[r] is now the end of cell r's particles, the beginning of cell r + 1's.
  std::uint32_t begin = 0;
  for (const std::uint32_t end : start) {
    std::sort(order.begin() + begin, order.begin() + end,
              [&](std::uint32_t a, std::uint32_t b) { return p.id[a] < p.id[b]; });
    begin = end;
  }
  return order;
}

void fill_cell_starts(const Particles& p, CellGrid& grid) {
  std::fill(grid.cell_start.begin(), grid.cell_start.end(), 0u);
  for (std::size_t i = 0; i < p.size(); ++i) ++grid.cell_start[grid.rank_of(p.sx[i], p.sy[i], p.sz[i]) + 1];
  std::partial_sum(grid.cell_start.begin(), grid.cell_start.end(), grid.cell_start.begin());
}

}  // namespace jamdem
