#include "src/leg_analysis.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "src/analysis.hpp"

namespace jamdem {

namespace {

// phi where K first rises through 1 (log-linear between rows), NaN if never.
double first_unjamming(const std::vector<double>& phi, const std::vector<double>& K) {
  for (std::size_t i = 1; i < K.size(); ++i)
    if (K[i] >= 1 && K[i - 1] < 1) {
      if (!std::isfinite(K[i]) || K[i - 1] <= 0) return phi[i];
      const double t = -std::log(K[i - 1]) / (std::log(K[i]) - std::log(K[i - 1]));
      return phi[i - 1] + t * (phi[i] - phi[i - 1]);
    }
  return std::numeric_limits<double>::quiet_NaN();
}

}  // namespace

std::vector<LegSummary> summarize_legs(const std::vector<double>& phi, const std::vector<double>& p,
                                       const std::vector<double>& K, const std::vector<double>& rate,
                                       const std::vector<double>& leg, const std::vector<double>& event_leg) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<LegSummary> out;
  for (std::size_t i = 0; i < leg.size();) {
    std::size_t end = i;
    while (end < leg.size() && leg[end] == leg[i]) ++end;
    LegSummary s;
    s.leg = static_cast<std::int64_t>(leg[i]);
    s.kind = rate[i] < 0 ? "loading" : rate[i] > 0 ? "unloading" : "hold";
    s.phi_from = phi[i], s.phi_to = phi[end - 1], s.p_from = p[i], s.p_to = p[end - 1];
    s.rows = static_cast<std::int64_t>(end - i);
    s.events = std::count(event_leg.begin(), event_leg.end(), leg[i]);
    const auto from = static_cast<std::ptrdiff_t>(i), to = static_cast<std::ptrdiff_t>(end);
    const std::vector<double> lphi(phi.begin() + from, phi.begin() + to), lK(K.begin() + from, K.begin() + to);
    s.phi_J = s.kind == "loading" ? first_jamming(lphi, lK) : nan;
    s.phi_unjam_K = s.kind == "unloading" ? first_unjamming(lphi, lK) : nan;
    s.phi_unjam_p = nan;
    if (s.kind == "unloading")
      for (std::size_t k = i; k < end; ++k)
        if (p[k] < 1e-6 * p[i]) {
          s.phi_unjam_p = phi[k];
          break;
        }
    out.push_back(s);
    i = end;
  }
  return out;
}

}  // namespace jamdem
