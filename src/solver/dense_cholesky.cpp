#include "dense_cholesky.hpp"
#include <petscsys.h>
#include <petscblaslapack.h>
#include <algorithm>
#include <cmath>
#include <cstring>

// PETSc wraps neither trtri nor trmm; declared with its name mangling and integer type.
#define THICKEN_LAPACK_TRTRI PETSCBLAS(trtri, TRTRI)
#define THICKEN_BLAS_TRMM PETSCBLAS(trmm, TRMM)
PETSC_EXTERN void THICKEN_LAPACK_TRTRI(const char*, const char*, const PetscBLASInt*, PetscScalar*, const PetscBLASInt*,
                                       PetscBLASInt*);
PETSC_EXTERN void THICKEN_BLAS_TRMM(const char*, const char*, const char*, const char*, const PetscBLASInt*,
                                    const PetscBLASInt*, const PetscScalar*, const PetscScalar*, const PetscBLASInt*,
                                    PetscScalar*, const PetscBLASInt*);

namespace thicken {

int DenseCholesky::factorise(int n, double* A, int lda) {
  const PetscBLASInt nb = kBlock, ld = lda;
  const double one = 1, minus_one = -1;
  inverses_.assign(static_cast<std::size_t>((n + kBlock - 1) / kBlock) * kBlock * kBlock, 0.0);
  for (int k = 0, b = 0; k < n; k += kBlock, ++b) {
    const PetscBLASInt kb = std::min(kBlock, n - k), rest = n - k - kb;
    double* Akk = A + k + static_cast<std::size_t>(lda) * k;
    PetscBLASInt info = 0;
    LAPACKpotrf_("U", &kb, Akk, &ld, &info);
    if (info != 0) return k + static_cast<int>(info);
    for (int d = 0; d < kb; ++d)
      if (!std::isfinite(Akk[d + static_cast<std::size_t>(lda) * d])) return k + d + 1;
    double* inverse = inverses_.data() + static_cast<std::size_t>(b) * kBlock * kBlock;
    for (int j = 0; j < kb; ++j)
      std::memcpy(inverse + kBlock * j, Akk + static_cast<std::size_t>(lda) * j, (j + 1) * sizeof(double));
    THICKEN_LAPACK_TRTRI("U", "N", &kb, inverse, &nb, &info);
    if (info != 0) return k + static_cast<int>(info);  // a zero pivot (not after a successful potrf)
    if (rest == 0) break;
    // U_kr = U_kk⁻ᵀ A_kr, then A_rr −= U_krᵀ U_kr (its upper triangle).
    double* Akr = A + k + static_cast<std::size_t>(lda) * (k + kb);
    THICKEN_BLAS_TRMM("L", "U", "T", "N", &kb, &rest, &one, inverse, &nb, Akr, &ld);
    double* Arr = Akr + kb;
    BLASsyrk_("U", "T", &rest, &kb, &minus_one, Akr, &ld, &one, Arr, &ld);
  }
  return 0;
}

void DenseCholesky::solve_transposed(int n, int columns, const double* U, int ldu, double* X, int ldx) const {
  const PetscBLASInt nb = kBlock, lu = ldu, lx = ldx, m = columns;
  const double one = 1, minus_one = -1;
  for (int k = 0, b = 0; k < n; k += kBlock, ++b) {
    const PetscBLASInt kb = std::min(kBlock, n - k), rest = n - k - kb;
    // X_k ← U_kk⁻ᵀ X_k, then the rows below: X_r −= U_krᵀ X_k.
    THICKEN_BLAS_TRMM("L", "U", "T", "N", &kb, &m, &one, inverses_.data() + static_cast<std::size_t>(b) * kBlock * kBlock,
                      &nb, X + k, &lx);
    if (rest > 0)
      BLASgemm_("T", "N", &rest, &m, &kb, &minus_one, U + k + static_cast<std::size_t>(ldu) * (k + kb), &lu, X + k, &lx,
                &one, X + k + kb, &lx);
  }
}

void DenseCholesky::solve(int n, int columns, const double* U, int ldu, double* X, int ldx) const {
  const PetscBLASInt nb = kBlock, lu = ldu, lx = ldx, m = columns;
  const double one = 1, minus_one = -1;
  for (int b = (n - 1) / kBlock; b >= 0 && n > 0; --b) {
    const int k = b * kBlock;
    const PetscBLASInt kb = std::min(kBlock, n - k), rest = n - k - kb;
    // X_k −= U_kr X_r (the rows below already solved), then X_k ← U_kk⁻¹ X_k.
    if (rest > 0)
      BLASgemm_("N", "N", &kb, &m, &rest, &minus_one, U + k + static_cast<std::size_t>(ldu) * (k + kb), &lu, X + k + kb,
                &lx, &one, X + k, &lx);
    THICKEN_BLAS_TRMM("L", "U", "N", "N", &kb, &m, &one, inverses_.data() + static_cast<std::size_t>(b) * kBlock * kBlock,
                      &nb, X + k, &lx);
  }
}

namespace {

// The dot products of the forward sweep run in K partial sums so that they vectorise (faster
// than potrs on separate columns; docs/performance.md, "Measurements behind the code").
template <int M>
void solve_interleaved(std::size_t n, const double* __restrict U, double* __restrict x) {
  constexpr int K = M == 4 ? 2 : 8;
  for (std::size_t j = 0; j < n; ++j) {
    const double* u = U + n * j;
    double s[K][M] = {};
    std::size_t i = 0;
    for (; i + K <= j; i += K)
      for (int k = 0; k < K; ++k)
        for (int c = 0; c < M; ++c) s[k][c] += u[i + k] * x[M * (i + k) + c];
    for (; i < j; ++i)
      for (int c = 0; c < M; ++c) s[0][c] += u[i] * x[M * i + c];
    for (int c = 0; c < M; ++c) {
      double sum = 0;
      for (int k = 0; k < K; ++k) sum += s[k][c];
      x[M * j + c] = (x[M * j + c] - sum) / u[j];
    }
  }
  typedef double V __attribute__((vector_size(32)));  // the four columns of one unknown (M = 4)
  for (std::size_t j = n; j-- > 0;) {
    const double* u = U + n * j;
    double y[M];
    for (int c = 0; c < M; ++c) y[c] = x[M * j + c] /= u[j];
    if constexpr (M == 4) {  // GCC vectorises the other widths along i, this one along c
      V yv, xi;
      std::memcpy(&yv, y, sizeof yv);
      for (std::size_t i = 0; i < j; ++i) {
        std::memcpy(&xi, x + 4 * i, sizeof xi);
        xi -= u[i] * yv;
        std::memcpy(x + 4 * i, &xi, sizeof xi);
      }
    } else {
      for (std::size_t i = 0; i < j; ++i)
        for (int c = 0; c < M; ++c) x[M * i + c] -= u[i] * y[c];
    }
  }
}

}  // namespace

void solve_dense_interleaved(std::size_t n, const double* U, double* x, int M) {
  if (M == 1) solve_interleaved<1>(n, U, x);
  else if (M == 2) solve_interleaved<2>(n, U, x);
  else solve_interleaved<4>(n, U, x);
}

}  // namespace thicken
