#include "src/contact_set.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <iterator>

namespace jamdem {

namespace {

double pair_key(std::uint32_t a, std::uint32_t b) {
  return std::ldexp(static_cast<double>(std::min(a, b)), 32) + std::max(a, b);
}

}  // namespace

std::vector<double> contact_pairs(const Particles& p, const NeighbourList& list, const ContactMeasurements& c) {
  std::vector<double> pairs;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::uint32_t e = list.offset[i]; e < list.offset[i + 1]; ++e) {
      const std::uint32_t a = p.id[i], b = p.id[list.neighbour[e]];
      if (c.in_contact[e] && a < b) pairs.push_back(pair_key(a, b));
    }
  std::sort(pairs.begin(), pairs.end());
  return pairs;
}

std::vector<double> frame_contacts(const std::vector<double> (&position)[3], const std::vector<double>& diameter,
                                   double L) {
  const std::size_t n = diameter.size();
  const double largest = n ? *std::max_element(diameter.begin(), diameter.end()) : 0;
  // Cells at least as wide as the largest contact distance, so that every
  // contact joins neighbouring cells; fewer than 3 a side would visit a
  // cell twice, so small boxes use one cell (all pairs).
  int cells = largest > 0 ? static_cast<int>(std::floor(L / largest)) : 1;
  if (cells < 3) cells = 1;
  const int reach = cells == 1 ? 0 : 1;
  const auto cell_index = [cells](int x, int y, int z) {
    const auto wrap = [cells](int c) { return static_cast<std::size_t>((c + cells) % cells); };
    return (wrap(x) * static_cast<std::size_t>(cells) + wrap(y)) * static_cast<std::size_t>(cells) + wrap(z);
  };
  std::vector<double> s[3];
  std::vector<std::array<int, 3>> cell_of(n);
  std::vector<std::vector<std::uint32_t>> members(static_cast<std::size_t>(cells) * cells * cells);
  for (int a = 0; a < 3; ++a) s[a].resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    for (int a = 0; a < 3; ++a) {
      s[a][i] = position[a][i] - std::floor(position[a][i]);
      cell_of[i][a] = std::min(cells - 1, static_cast<int>(s[a][i] * cells));
    }
    members[cell_index(cell_of[i][0], cell_of[i][1], cell_of[i][2])].push_back(static_cast<std::uint32_t>(i));
  }
  std::vector<double> pairs;
  const auto test = [&](std::uint32_t i, std::uint32_t j) {
    double r2 = 0;
    for (int a = 0; a < 3; ++a) r2 += std::pow(L * minimum_image(s[a][i] - s[a][j]), 2);
    if (r2 < std::pow(0.5 * (diameter[i] + diameter[j]), 2)) pairs.push_back(pair_key(i, j));
  };
  for (std::uint32_t i = 0; i < n; ++i) {
    const auto [cx, cy, cz] = cell_of[i];
    for (int ox = -reach; ox <= reach; ++ox)
      for (int oy = -reach; oy <= reach; ++oy)
        for (int oz = -reach; oz <= reach; ++oz)
          for (std::uint32_t j : members[cell_index(cx + ox, cy + oy, cz + oz)])
            if (j > i) test(i, j);  // each pair once
  }
  std::sort(pairs.begin(), pairs.end());
  return pairs;
}

std::pair<std::int64_t, std::int64_t> contact_changes(const std::vector<double>& before,
                                                      const std::vector<double>& after) {
  std::vector<double> broken, made;
  std::set_difference(before.begin(), before.end(), after.begin(), after.end(), std::back_inserter(broken));
  std::set_difference(after.begin(), after.end(), before.begin(), before.end(), std::back_inserter(made));
  return {static_cast<std::int64_t>(broken.size()), static_cast<std::int64_t>(made.size())};
}

}  // namespace jamdem
