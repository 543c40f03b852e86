// Dense Cholesky kernels for the block Cholesky's supernodes and the separator's Schur
// complement across ranks: A = UᵀU with U upper triangular, column-major (LAPACK's "U").
//
// The factorisation is LAPACK's blocked right-looking one (dpotrf's) by 64 columns: each
// diagonal block by potrf, the block's row of U, and the trailing update by syrk. The block's
// row is a triangular multiply with the block's inverse (trtri, trmm) instead of a triangular
// solve: serial OpenBLAS (0.3.21, Debian 12) runs trsm several times slower than trmm, and its
// potrf uses trsm, so this is faster than its potrf (docs/performance.md, "Measurements behind
// the code"). Only 64 × 64 diagonal blocks are inverted, so the inverse's error grows with those
// blocks' condition, not the whole factor's.
#pragma once
#include <cstddef>
#include <vector>

namespace thicken {

class DenseCholesky {
 public:
  // A ← U (its upper triangle; the strict lower one is not read), n × n with leading dimension
  // lda. Returns 0, or as LAPACK's potrf the 1-based column whose pivot is not positive (or not
  // finite: potrf lets a NaN through); U is then unusable.
  int factorise(int n, double* A, int lda);
  // X ← U⁻ᵀ X for the `columns` columns of X (n rows, leading dimension ldx), with U from the
  // last factorise (of n unknowns, leading dimension ldu): forward substitution by blocks, the
  // blocks' inverses multiplied and the rest updated by gemm.
  void solve_transposed(int n, int columns, const double* U, int ldu, double* X, int ldx) const;
  // X ← U⁻¹ X, the same way from the last block up (back substitution).
  void solve(int n, int columns, const double* U, int ldu, double* X, int ldx) const;

  static constexpr int kBlock = 64;

 private:
  std::vector<double> inverses_;  // the diagonal blocks' U_kk⁻¹, kBlock² each (upper triangle)
};

// x ← (UᵀU)⁻¹ x for M (1, 2 or 4) interleaved columns (unknown u of column c at x[M u + c]),
// U n × n with leading dimension n:
// Uᵀ y = x by dot products with U's columns, then U x = y by updates along them (potrs's
// arithmetic, without separate columns).
void solve_dense_interleaved(std::size_t n, const double* U, double* x, int M);

}  // namespace thicken
