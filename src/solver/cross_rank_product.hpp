// The product of R_FU with two columns across ranks in one pass over the matrix. PETSc's
// MPISBAIJ product takes one column at a time (and its off-diagonal part is private), so the
// lockstep CG of two systems paid two full passes per iteration on several ranks, where one
// rank fuses them (multiply_symmetric_blocks). Here:
//   y_i = Σ_j∈rank A_ij x_j   over the diagonal part's stored blocks, both columns at once;
//       + Σ_g R_ig x_g        over the pairs of an owned particle i with a ghost g, from this
//                             rank's own copy of R_ig (both ranks of such a pair evaluate it, and
//                             each adds to its own particle's rows: no reverse communication);
// the ghosts' x_g by one scatter of both columns.
#pragma once
#include "thicken/pairs.hpp"
#include "thicken/types.hpp"
#include <petscmat.h>
#include <algorithm>
#include <vector>

namespace thicken {

class CrossRankProduct {
 public:
  CrossRankProduct();  // registers its -log_view event
  ~CrossRankProduct() { destroy(); }
  CrossRankProduct(const CrossRankProduct&) = delete;
  CrossRankProduct& operator=(const CrossRankProduct&) = delete;

  // For a new pattern: `owned` particles 0 … owned − 1 (local block k of the vectors of
  // `layout`, global block row rows[k]), then the ghosts; pattern: the local pairs.
  void create(Vec layout, int owned, const std::vector<PetscInt>& rows, const std::vector<PairIndex>& pattern);
  void destroy();
  // The assembly: zero the copies, then the 6×6 block R_FU of pair `pair`, rows and columns
  // 0–2 those of particle i, 3–5 of j (either order of the pattern's pair).
  void zero() { std::fill(blocks_.begin(), blocks_.end(), 0.0); }
  void add(int pair, int i, int j, const Mat6& block);
  // y = A x for two interleaved columns (unknown u of column c at [2u + c], this rank's
  // unknowns); A the assembled MPISBAIJ matrix of the same pattern. Collective.
  void multiply(Mat A, const double* x, double* y);

 private:
  // Per pair of the pattern: its index among the cross pairs, or −1.
  std::vector<int> cross_of_pair_;
  int owned_count_ = 0;
  // Per cross pair: the owned particle, the ghost's index among the scattered ghosts, and R_ig
  // row-major (9 per pair).
  std::vector<int> owned_, ghost_;
  std::vector<double> blocks_;
  Vec interleaved_ = nullptr;  // x's layout (its array placed at each product)
  VecScatter scatter_ = nullptr;
  Vec ghosts_ = nullptr;
};

}  // namespace thicken
