#include "thicken/cross_rank_product.hpp"
#include "thicken/block_cholesky.hpp"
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
  check(ISCreateBlock(PETSC_COMM_SELF, 3, static_cast<PetscInt>(ghost_rows.size()), ghost_rows.data(), PETSC_COPY_VALUES,
                      &from.is),
        "ISCreateBlock");
  for (int c = 0; c < 2; ++c) {
    check(VecCreateSeq(PETSC_COMM_SELF, 3 * static_cast<PetscInt>(ghost_rows.size()), &ghosts_[c]), "VecCreateSeq");
    check(VecScatterCreate(layout, from.is, ghosts_[c], nullptr, &scatter_[c]), "VecScatterCreate");
  }
}

void CrossRankProduct::destroy() {
  for (int c = 0; c < 2; ++c) {
    VecScatterDestroy(&scatter_[c]);
    VecDestroy(&ghosts_[c]);
  }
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

void CrossRankProduct::multiply(Mat A, Vec const x[2], Vec const y[2]) {
  PetscLogEventBegin(product_event(), 0, 0, 0, 0);
  for (int c = 0; c < 2; ++c)
    check(VecScatterBegin(scatter_[c], x[c], ghosts_[c], INSERT_VALUES, SCATTER_FORWARD), "VecScatterBegin");
  // The diagonal part while the ghosts travel.
  Mat Ad;
  check(MatGetDiagonalBlock(A, &Ad), "MatGetDiagonalBlock");
  multiply_symmetric_blocks(Ad, x, y, work_);
  for (int c = 0; c < 2; ++c) {
    check(VecScatterEnd(scatter_[c], x[c], ghosts_[c], INSERT_VALUES, SCATTER_FORWARD), "VecScatterEnd");
    const PetscScalar* g;
    PetscScalar* out;
    check(VecGetArrayRead(ghosts_[c], &g), "VecGetArrayRead");
    check(VecGetArray(y[c], &out), "VecGetArray");
    for (std::size_t k = 0; k < owned_.size(); ++k) {
      const double* b = blocks_.data() + 9 * k;
      const double* xg = g + 3 * ghost_[k];
      double* yi = out + 3 * owned_[k];
      for (int a = 0; a < 3; ++a) yi[a] += b[3 * a] * xg[0] + b[3 * a + 1] * xg[1] + b[3 * a + 2] * xg[2];
    }
    check(VecRestoreArray(y[c], &out), "VecRestoreArray");
    check(VecRestoreArrayRead(ghosts_[c], &g), "VecRestoreArrayRead");
  }
  PetscLogEventEnd(product_event(), 0, 0, 0, 0);
}

}  // namespace thicken
