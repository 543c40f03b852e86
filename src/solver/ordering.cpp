#include "thicken/ordering.hpp"
#include "thicken/resistance_solver.hpp"
#include <metis.h>
#include <algorithm>

namespace thicken {

std::vector<int> nested_dissection(int n, const std::vector<PairIndex>& pattern) {
  std::vector<int> position(n);
  for (int i = 0; i < n; ++i) position[i] = i;
  if (n < 3 || pattern.empty()) return position;
  std::vector<std::vector<idx_t>> adjacent(n);
  for (const auto& [i, j] : pattern) {
    adjacent[i].push_back(j);
    adjacent[j].push_back(i);
  }
  std::vector<idx_t> xadj(1, 0), adjncy;
  for (auto& a : adjacent) {
    std::sort(a.begin(), a.end());
    adjncy.insert(adjncy.end(), a.begin(), std::unique(a.begin(), a.end()));
    xadj.push_back(static_cast<idx_t>(adjncy.size()));
  }
  idx_t vertices = n;
  idx_t options[METIS_NOPTIONS];
  METIS_SetDefaultOptions(options);
  options[METIS_OPTION_SEED] = 1;
  // The best of 4 separators at each level: at N = 4·10⁴ 14 % fewer factor flops than METIS's
  // default single one (2.11·10⁹ against 2.44·10⁹), for 0.4 s instead of 0.16 s per new pattern
  // (a few per thousand steps); no change at N = 10³ (docs/performance.md).
  options[METIS_OPTION_NSEPS] = 4;
  std::vector<idx_t> perm(n), iperm(n);
  if (METIS_NodeND(&vertices, xadj.data(), adjncy.data(), nullptr, options, perm.data(), iperm.data()) != METIS_OK)
    throw SolveError("METIS could not order the resistance matrix");
  for (int i = 0; i < n; ++i) position[i] = static_cast<int>(iperm[i]);
  return position;
}

}  // namespace thicken
