#include "kernels/decomposition.hpp"

#include <algorithm>
#include <cmath>

namespace jamdem {

std::vector<std::size_t> split_shares(std::size_t n, std::size_t team, std::size_t window, const Decomposition& old,
                                      const std::vector<double>* busy) {
  const std::size_t windows = (n + window - 1) / window;
  std::vector<double> speed(team, 1.0);
  if (busy && old.team == static_cast<int>(team) && old.share.back() == n && busy->size() >= team)
    for (std::size_t t = 0; t < team; ++t)
      if ((*busy)[t] > 0 && old.share[t + 1] > old.share[t])
        speed[t] = static_cast<double>(old.share[t + 1] - old.share[t]) / (*busy)[t];
  double total = 0;
  for (double v : speed) total += v;
  std::vector<std::size_t> share(team + 1, n);
  share[0] = 0;
  double sum = 0;
  std::size_t last = 0;  // the previous boundary, in windows
  for (std::size_t t = 1; t < team; ++t) {
    sum += speed[t - 1];
    std::size_t w = static_cast<std::size_t>(std::llround(sum / total * static_cast<double>(windows)));
    if (windows >= team) w = std::clamp(w, last + 1, windows - (team - t));  // one window each at least
    share[t] = std::min(n, w * window);
    last = w;
  }
  return share;
}

void plan_exchange(std::size_t n, Decomposition& d) {
  const std::size_t t = static_cast<std::size_t>(omp_get_thread_num()), team = d.ghosts.size();
#pragma omp single
  {
    d.exports.resize(team);
    d.ghost_record.resize(team);
    d.record_of.resize(n);
  }
  // This thread's exports: the particles of its share in any other thread's ghosts.
  const ThreadShare mine = d.this_thread();
  thread_local std::vector<std::uint8_t> wanted;
  wanted.assign(mine.size(), 0);
  for (std::size_t u = 0; u < team; ++u)
    if (u != t)
      for (std::uint32_t j : d.ghosts[u])
        if (j >= mine.begin && j < mine.end) wanted[j - mine.begin] = 1;
  d.exports[t].clear();
  for (std::size_t i = 0; i < mine.size(); ++i)
    if (wanted[i]) d.exports[t].push_back(static_cast<std::uint32_t>(mine.begin + i));
#pragma omp barrier
#pragma omp single
  {
    d.export_begin.assign(team + 1, 0);
    for (std::size_t u = 0; u < team; ++u) d.export_begin[u + 1] = d.export_begin[u] + d.exports[u].size();
  }
  for (std::size_t e = 0; e < d.exports[t].size(); ++e)
    d.record_of[d.exports[t][e]] = static_cast<std::uint32_t>(d.export_begin[t] + e);
#pragma omp barrier
  d.ghost_record[t].resize(d.ghosts[t].size());
  std::transform(d.ghosts[t].begin(), d.ghosts[t].end(), d.ghost_record[t].begin(),
                 [&](std::uint32_t j) { return d.record_of[j]; });
}

}  // namespace jamdem
