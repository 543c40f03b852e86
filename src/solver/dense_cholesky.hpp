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

  static constexpr int kBlock = 64;

 private:
  std::vector<double> inverses_;  // the diagonal blocks' U_kk⁻¹, kBlock² each (upper triangle)
};

// The two halves of a solve with a front's factor, for M (1, 2 or 4) interleaved columns
// (unknown u of column c at x[M u + c]): U's first p rows over n columns, column-major with
// leading dimension ld, U_oo (p × p, upper) and U_or (p × (n − p)), in double or single
// precision (the vectors always double).
//   front_forward:  x_o ← U_oo⁻ᵀ x_o, then x_r ← x_r − U_orᵀ x_o (dot products with U's columns);
//   front_backward: x_o ← U_oo⁻¹ (x_o − U_or x_r) (updates along U's columns), x_r as it is.
// With p = n the two are a whole solve, x ← (UᵀU)⁻¹ x.
void front_forward(std::size_t n, std::size_t p, const double* U, std::size_t ld, double* x, int M);
void front_forward(std::size_t n, std::size_t p, const float* U, std::size_t ld, double* x, int M);
void front_backward(std::size_t n, std::size_t p, const double* U, std::size_t ld, double* x, int M);
void front_backward(std::size_t n, std::size_t p, const float* U, std::size_t ld, double* x, int M);

}  // namespace thicken
