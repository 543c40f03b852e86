#include "ordering.hpp"
#include "thicken/held_signals.hpp"
#include "thicken/resistance_solver.hpp"
#include <metis.h>
#include <algorithm>

namespace thicken {

std::vector<int> nested_dissection(int n, const std::vector<PairIndex>& pattern) {
  std::vector<int> position(n);
  for (int i = 0; i < n; ++i) position[i] = i;
  if (n < 3 || pattern.empty()) return position;
  // The graph in CSR (both directions of every pair), each row sorted and without repeats:
  // counted, filled, then compacted in place.
  std::vector<idx_t> xadj(n + 1, 0), adjncy(2 * pattern.size());
  for (const auto& [i, j] : pattern) ++xadj[i + 1], ++xadj[j + 1];
  for (int v = 0; v < n; ++v) xadj[v + 1] += xadj[v];
  std::vector<idx_t> fill(xadj.begin(), xadj.end() - 1);
  for (const auto& [i, j] : pattern) adjncy[fill[i]++] = j, adjncy[fill[j]++] = i;
  idx_t kept = 0;
  for (int v = 0; v < n; ++v) {
    idx_t* row = adjncy.data() + xadj[v];
    const idx_t length = xadj[v + 1] - xadj[v];
    std::sort(row, row + length);
    const idx_t unique = static_cast<idx_t>(std::unique(row, row + length) - row);
    std::copy(row, row + unique, adjncy.data() + kept);
    xadj[v] = kept;
    kept += unique;
  }
  xadj[n] = kept;
  adjncy.resize(kept);
  idx_t vertices = n;
  idx_t options[METIS_NOPTIONS];
  METIS_SetDefaultOptions(options);
  options[METIS_OPTION_SEED] = 1;
  // The best of 4 separators at each level: about 14 % fewer factor flops than METIS's default
  // single one on a dense packing, for an ordering that takes about twice as long. New patterns
  // come every few tens of steps in dense states, where the two settings cost about the same
  // per step (docs/performance.md, "Measurements behind the code").
  options[METIS_OPTION_NSEPS] = 4;
  std::vector<idx_t> perm(n), iperm(n);
  int status;
  {
    const MetisCallSignals guard;  // METIS would catch SIGTERM and leave its handler one-shot (held_signals.hpp)
    status = METIS_NodeND(&vertices, xadj.data(), adjncy.data(), nullptr, options, perm.data(), iperm.data());
  }
  if (status != METIS_OK) throw SolveError("METIS could not order the resistance matrix");
  for (int i = 0; i < n; ++i) position[i] = static_cast<int>(iperm[i]);
  return position;
}

}  // namespace thicken
