#include "src/rattlers.hpp"

namespace jamdem {

RattlerCount remove_rattlers(const std::vector<std::uint32_t>& offset,
                             const std::vector<std::uint32_t>& partner,
                             const std::vector<std::uint8_t>& touching, int min_contacts) {
  const std::size_t n = offset.size() - 1;
  std::vector<int> z(n, 0);
  for (std::size_t i = 0; i < n; ++i)
    for (std::uint32_t e = offset[i]; e < offset[i + 1]; ++e) z[i] += touching[e];
  std::vector<std::uint8_t> removed(n, 0);
  std::vector<std::uint32_t> queue;
  for (std::size_t i = 0; i < n; ++i)
    if (z[i] < min_contacts) {
      removed[i] = 1;
      queue.push_back(static_cast<std::uint32_t>(i));
    }
  RattlerCount out;
  while (!queue.empty()) {
    const std::uint32_t i = queue.back();
    queue.pop_back();
    ++out.rattlers;
    for (std::uint32_t e = offset[i]; e < offset[i + 1]; ++e) {
      const std::uint32_t j = partner[e];
      if (!touching[e] || removed[j]) continue;
      if (--z[j] < min_contacts) {
        removed[j] = 1;
        queue.push_back(j);
      }
    }
  }
  std::int64_t ends = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (!removed[i]) ends += z[i];
  out.contacts = ends / 2;
  return out;
}

}  // namespace jamdem
