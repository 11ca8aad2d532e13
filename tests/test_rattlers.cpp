// Rattler removal on hand-built contact networks.
#include <gtest/gtest.h>

#include "src/rattlers.hpp"

namespace jamdem::test {
namespace {

// Build a symmetric CSR network (all entries touching) from an edge list.
struct Network {
  std::vector<std::uint32_t> offset, partner;
  std::vector<std::uint8_t> touching;
  Network(std::size_t n, const std::vector<std::pair<int, int>>& edges) {
    std::vector<std::vector<std::uint32_t>> adj(n);
    for (auto [a, b] : edges) {
      adj[a].push_back(b);
      adj[b].push_back(a);
    }
    offset.push_back(0);
    for (auto& list : adj) {
      partner.insert(partner.end(), list.begin(), list.end());
      offset.push_back(static_cast<std::uint32_t>(partner.size()));
    }
    touching.assign(partner.size(), 1);
  }
};

std::vector<std::pair<int, int>> complete_graph(int first, int count) {
  std::vector<std::pair<int, int>> e;
  for (int i = first; i < first + count; ++i)
    for (int j = i + 1; j < first + count; ++j) e.push_back({i, j});
  return e;
}

TEST(Rattlers, CompleteGraphOfFiveHasNone) {
  Network net(5, complete_graph(0, 5));  // each has 4 contacts
  const RattlerCount r = remove_rattlers(net.offset, net.partner, net.touching);
  EXPECT_EQ(r.rattlers, 0);
  EXPECT_EQ(r.contacts, 10);
}

TEST(Rattlers, RemovalCascadesAlongAChain) {
  // A 5-clique (0..4) plus a chain 5-6-7 hanging off particle 0 through
  // particles with too few contacts: 7 has 1 contact, 6 has 2, 5 has 4
  // (0, 6 and two more in the clique: 1, 2), so removing 7 then 6 leaves 5
  // with 3 and it goes too; the clique keeps 4 each and stays.
  auto edges = complete_graph(0, 5);
  edges.insert(edges.end(), {{5, 0}, {5, 1}, {5, 2}, {5, 6}, {6, 7}});
  Network net(8, edges);
  const RattlerCount r = remove_rattlers(net.offset, net.partner, net.touching);
  EXPECT_EQ(r.rattlers, 3);
  EXPECT_EQ(r.contacts, 10);
}

TEST(Rattlers, CascadeCanDissolveEverything) {
  // A ring: every particle has 2 contacts.
  std::vector<std::pair<int, int>> ring;
  for (int i = 0; i < 10; ++i) ring.push_back({i, (i + 1) % 10});
  Network net(10, ring);
  const RattlerCount r = remove_rattlers(net.offset, net.partner, net.touching);
  EXPECT_EQ(r.rattlers, 10);
  EXPECT_EQ(r.contacts, 0);
}

TEST(Rattlers, OnlyTouchingEntriesCount) {
  Network net(5, complete_graph(0, 5));
  net.touching[0] = 0;  // particle 0 loses one contact in its own list...
  for (std::uint32_t e = net.offset[1]; e < net.offset[2]; ++e)
    if (net.partner[e] == 0) net.touching[e] = 0;  // ...and particle 1 the same one
  const RattlerCount r = remove_rattlers(net.offset, net.partner, net.touching);
  EXPECT_EQ(r.rattlers, 5);  // 0 and 1 drop to 3, then the rest to 2
}

}  // namespace
}  // namespace jamdem::test
