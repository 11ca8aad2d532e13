#pragma once
// Rattler removal (SPEC section 6): a rattler has fewer than 4 contacts;
// removing one takes its contacts away from its partners, which may make them
// rattlers in turn, until none is left.
#include <cstdint>
#include <vector>

namespace jamdem {

struct RattlerCount {
  std::int64_t rattlers = 0;
  std::int64_t contacts = 0;  // contacts between non-rattlers (each counted once)
};

// The contact network as a symmetric CSR adjacency list: particle i's
// partners are partner[offset[i] .. offset[i+1]) where touching[e] is set.
RattlerCount remove_rattlers(const std::vector<std::uint32_t>& offset,
                             const std::vector<std::uint32_t>& partner,
                             const std::vector<std::uint8_t>& touching, int min_contacts = 4);

}  // namespace jamdem
