#include "cross_rank_product.hpp"
#include "block_cholesky.hpp"
#include "petsc_check.hpp"
#include <cstring>

namespace thicken {

namespace {

// -log_view event: one two-column product.
PetscLogEvent product_event() {
  static const PetscLogEvent e = [] {
    PetscLogEvent ev;
    PetscLogEventRegister("CrossRankMult2", MAT_CLASSID, &ev);
    return ev;
  }();
  return e;
}

}  // namespace

CrossRankProduct::CrossRankProduct() { product_event(); }

void CrossRankProduct::create(Vec layout, int owned, const std::vector<PetscInt>& rows,
                              const std::vector<PairIndex>& pattern) {
  destroy();
  cross_of_pair_.assign(pattern.size(), -1);
  owned_count_ = owned;
  owned_.clear();
  ghost_.clear();
  // The ghosts coupled to an owned particle, numbered in the order first met.
  std::vector<int> ghost_index(rows.size(), -1);
  std::vector<PetscInt> ghost_rows;
  for (std::size_t p = 0; p < pattern.size(); ++p) {
    const auto [i, j] = pattern[p];
    const bool mine_i = i < owned, mine_j = j < owned;
    if (mine_i == mine_j) continue;
    const int g = mine_i ? j : i;
    if (ghost_index[g] < 0) {
      ghost_index[g] = static_cast<int>(ghost_rows.size());
      ghost_rows.push_back(rows[g]);
    }
    cross_of_pair_[p] = static_cast<int>(owned_.size());
    owned_.push_back(mine_i ? i : j);
    ghost_.push_back(ghost_index[g]);
  }
  blocks_.assign(9 * owned_.size(), 0.0);
  struct Indices {  // released also when a PETSc call below fails
    IS is = nullptr;
    ~Indices() { ISDestroy(&is); }
  } from;
  // Both columns interleaved: 6 entries per particle, global block b the particle of row b.
  THICKEN_PETSC_CALL(ISCreateBlock(PETSC_COMM_SELF, 6, static_cast<PetscInt>(ghost_rows.size()), ghost_rows.data(),
                                   PETSC_COPY_VALUES, &from.is));
  MPI_Comm comm;
  THICKEN_PETSC_CALL(PetscObjectGetComm(reinterpret_cast<PetscObject>(layout), &comm));
  THICKEN_PETSC_CALL(
      VecCreateMPIWithArray(comm, 6, 6 * static_cast<PetscInt>(owned), PETSC_DECIDE, nullptr, &interleaved_));
  THICKEN_PETSC_CALL(VecCreateSeq(PETSC_COMM_SELF, 6 * static_cast<PetscInt>(ghost_rows.size()), &ghosts_));
  THICKEN_PETSC_CALL(VecScatterCreate(interleaved_, from.is, ghosts_, nullptr, &scatter_));
}

void CrossRankProduct::destroy() {
  VecScatterDestroy(&scatter_);
  VecDestroy(&ghosts_);
  VecDestroy(&interleaved_);
}

void CrossRankProduct::add(int pair, int i, int j, const Mat6& block) {
  const int k = cross_of_pair_.at(pair);
  if (k < 0) return;
  // R_ig: the owned particle's rows, the ghost's columns.
  const int r = i < owned_count_ ? 0 : 3, c = 3 - r;
  if ((r == 0 ? i : j) != owned_[k]) throw SolveError("cross-rank product: a pair other than the pattern's");
  double* b = blocks_.data() + 9 * static_cast<std::size_t>(k);
  for (int a = 0; a < 3; ++a)
    for (int e = 0; e < 3; ++e) b[3 * a + e] += block(r + a, c + e);
}

void CrossRankProduct::multiply(Mat A, const double* x, double* y) {
  PetscLogEventBegin(product_event(), 0, 0, 0, 0);
  // A forward scatter only reads x.
  THICKEN_PETSC_CALL(VecPlaceArray(interleaved_, const_cast<double*>(x)));
  THICKEN_PETSC_CALL(VecScatterBegin(scatter_, interleaved_, ghosts_, INSERT_VALUES, SCATTER_FORWARD));
  // The diagonal part while the ghosts travel.
  Mat Ad;
  THICKEN_PETSC_CALL(MatGetDiagonalBlock(A, &Ad));
  multiply_symmetric_blocks(Ad, x, y);
  THICKEN_PETSC_CALL(VecScatterEnd(scatter_, interleaved_, ghosts_, INSERT_VALUES, SCATTER_FORWARD));
  THICKEN_PETSC_CALL(VecResetArray(interleaved_));
  const PetscScalar* g;
  THICKEN_PETSC_CALL(VecGetArrayRead(ghosts_, &g));
  for (std::size_t k = 0; k < owned_.size(); ++k) {
    const double* b = blocks_.data() + 9 * k;
    const double* xg = g + 6 * ghost_[k];
    double* yi = y + 6 * owned_[k];
    for (int a = 0; a < 3; ++a)
      for (int c = 0; c < 2; ++c) yi[2 * a + c] += b[3 * a] * xg[c] + b[3 * a + 1] * xg[2 + c] + b[3 * a + 2] * xg[4 + c];
  }
  THICKEN_PETSC_CALL(VecRestoreArrayRead(ghosts_, &g));
  PetscLogEventEnd(product_event(), 0, 0, 0, 0);
}

}  // namespace thicken
