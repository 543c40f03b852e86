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

namespace {

// The dot products of the forward sweep run in K partial sums so that they vectorise (faster
// than potrs on separate columns; docs/performance.md, "Measurements behind the code").
template <int M, class T>
void forward_interleaved(std::size_t n, std::size_t p, const T* __restrict U, std::size_t ld, double* __restrict x) {
  constexpr int K = M == 4 ? 2 : 8;
  for (std::size_t j = 0; j < n; ++j) {
    const T* u = U + ld * j;
    const std::size_t m = std::min(j, p);
    double s[K][M] = {};
    std::size_t i = 0;
    for (; i + K <= m; i += K)
      for (int k = 0; k < K; ++k)
        for (int c = 0; c < M; ++c) s[k][c] += static_cast<double>(u[i + k]) * x[M * (i + k) + c];
    for (; i < m; ++i)
      for (int c = 0; c < M; ++c) s[0][c] += static_cast<double>(u[i]) * x[M * i + c];
    for (int c = 0; c < M; ++c) {
      double sum = 0;
      for (int k = 0; k < K; ++k) sum += s[k][c];
      x[M * j + c] -= sum;
      if (j < p) x[M * j + c] /= static_cast<double>(u[j]);
    }
  }
}

template <int M, class T>
void backward_interleaved(std::size_t n, std::size_t p, const T* __restrict U, std::size_t ld, double* __restrict x) {
  typedef double V __attribute__((vector_size(32)));  // the four columns of one unknown (M = 4)
  for (std::size_t j = n; j-- > 0;) {
    const T* u = U + ld * j;
    double y[M];
    for (int c = 0; c < M; ++c) y[c] = j < p ? x[M * j + c] /= static_cast<double>(u[j]) : x[M * j + c];
    const std::size_t m = std::min(j, p);
    if constexpr (M == 4) {  // GCC vectorises the other widths along i, this one along c
      V yv, xi;
      std::memcpy(&yv, y, sizeof yv);
      for (std::size_t i = 0; i < m; ++i) {
        std::memcpy(&xi, x + 4 * i, sizeof xi);
        xi -= static_cast<double>(u[i]) * yv;
        std::memcpy(x + 4 * i, &xi, sizeof xi);
      }
    } else {
      for (std::size_t i = 0; i < m; ++i)
        for (int c = 0; c < M; ++c) x[M * i + c] -= static_cast<double>(u[i]) * y[c];
    }
  }
}

template <class T>
void forward_of(std::size_t n, std::size_t p, const T* U, std::size_t ld, double* x, int M) {
  if (M == 1) forward_interleaved<1>(n, p, U, ld, x);
  else if (M == 2) forward_interleaved<2>(n, p, U, ld, x);
  else forward_interleaved<4>(n, p, U, ld, x);
}

template <class T>
void backward_of(std::size_t n, std::size_t p, const T* U, std::size_t ld, double* x, int M) {
  if (M == 1) backward_interleaved<1>(n, p, U, ld, x);
  else if (M == 2) backward_interleaved<2>(n, p, U, ld, x);
  else backward_interleaved<4>(n, p, U, ld, x);
}

}  // namespace

void front_forward(std::size_t n, std::size_t p, const double* U, std::size_t ld, double* x, int M) {
  forward_of(n, p, U, ld, x, M);
}
void front_forward(std::size_t n, std::size_t p, const float* U, std::size_t ld, double* x, int M) {
  forward_of(n, p, U, ld, x, M);
}
void front_backward(std::size_t n, std::size_t p, const double* U, std::size_t ld, double* x, int M) {
  backward_of(n, p, U, ld, x, M);
}
void front_backward(std::size_t n, std::size_t p, const float* U, std::size_t ld, double* x, int M) {
  backward_of(n, p, U, ld, x, M);
}

}  // namespace thicken
