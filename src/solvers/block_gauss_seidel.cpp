// block_gauss_seidel.cpp — block_gauss_seidel.h: the rows of a graph.
#include "solvers/block_gauss_seidel.h"

#include <algorithm>
#include <utility>

namespace partsim {

void BlockGraph::build(std::size_t n, const std::vector<std::uint32_t>& ea,
                       const std::vector<std::uint32_t>& eb) {
  // Counting sort by row: each edge (a, b) is an entry of row a and one of row b; within a
  // row, the lower neighbours first (in edge order), then the upper ones.
  std::vector<std::uint32_t> lower(n, 0), upper(n, 0);
  for (std::size_t e = 0; e < ea.size(); ++e) {
    if (ea[e] == eb[e]) continue;
    const std::uint32_t lo = ea[e] < eb[e] ? ea[e] : eb[e], hi = ea[e] ^ eb[e] ^ lo;
    ++upper[lo], ++lower[hi];
  }
  start.assign(n + 1, 0);
  lowerEnd.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    lowerEnd[i] = start[i] + lower[i];
    start[i + 1] = lowerEnd[i] + upper[i];
  }
  nbr.resize(start[n]);
  edge.resize(start[n]);
  std::vector<std::uint32_t> nextLower(start.begin(), start.end() - 1), nextUpper(lowerEnd);
  for (std::size_t e = 0; e < ea.size(); ++e) {
    if (ea[e] == eb[e]) continue;
    const std::uint32_t lo = ea[e] < eb[e] ? ea[e] : eb[e], hi = ea[e] ^ eb[e] ^ lo;
    const auto id = static_cast<std::uint32_t>(e);
    nbr[nextUpper[lo]] = hi, edge[nextUpper[lo]++] = id;
    nbr[nextLower[hi]] = lo, edge[nextLower[hi]++] = id;
  }
  // Within a row, the lower neighbours ascending and the upper ones descending: a sweep then
  // adds the neighbour it updated last (i - 1 forward, i + 1 backward) last, so the other
  // terms of the row's sum need not wait for it.
  std::vector<std::pair<std::uint32_t, std::uint32_t>> row;
  const auto sortRange = [&](std::uint32_t b, std::uint32_t e, bool ascending) {
    row.clear();
    for (std::uint32_t k = b; k < e; ++k) row.emplace_back(nbr[k], edge[k]);
    std::stable_sort(row.begin(), row.end(), [&](const auto& x, const auto& y) {
      return ascending ? x.first < y.first : x.first > y.first;
    });
    for (std::uint32_t k = b; k < e; ++k) nbr[k] = row[k - b].first, edge[k] = row[k - b].second;
  };
  for (std::size_t i = 0; i < n; ++i) {
    sortRange(start[i], lowerEnd[i], true);
    sortRange(lowerEnd[i], start[i + 1], false);
  }
}

}  // namespace partsim
