#pragma once
// What each leg of a run (src/legs.hpp) did, from its series rows: for
// `jamdem analyze` (src/analysis.hpp), which writes it as [[legs]] and the
// cycle-to-cycle shift of phi_J.
//
// Definitions. A leg loads (phi rises), unloads (phi falls) or holds. On a
// loading leg phi_J is where K = E_k/E_p falls through 1 (as for the first
// jamming); on an unloading leg, phi_unjam_K is where K rises through 1 and
// phi_unjam_p the first row where p is below 1e-6 of its value at the leg's
// start (where p vanishes). NaN where the leg never crosses.
#include <cstdint>
#include <string>
#include <vector>

namespace jamdem {

struct LegSummary {
  std::int64_t leg = 0;
  std::string kind;  // "loading", "unloading" or "hold"
  double phi_from = 0, phi_to = 0, p_from = 0, p_to = 0;
  std::int64_t rows = 0, events = 0;
  double phi_J = 0;                       // loading
  double phi_unjam_K = 0, phi_unjam_p = 0;  // unloading
};

// The series columns (phi, p, K, edot_v and leg per row) and the events' legs.
std::vector<LegSummary> summarize_legs(const std::vector<double>& phi, const std::vector<double>& p,
                                       const std::vector<double>& K, const std::vector<double>& rate,
                                       const std::vector<double>& leg, const std::vector<double>& event_leg);

}  // namespace jamdem
