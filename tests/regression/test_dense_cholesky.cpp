// The dense Cholesky kernels (solver/dense_cholesky.cpp) of the supernodes and the separator:
// the blocked factorisation gives UᵀU = A to round-off for sizes below, at and across its
// 64-column blocks and with a leading dimension above n, on a matrix whose condition is about
// 10⁶; the blocked U⁻ᵀ X and U⁻¹ X equal triangular solves; a pivot that is not positive, or not
// finite, is named as LAPACK's potrf names it (1-based); the interleaved solves of 1, 2 and
// 4 columns solve A x = b.
#include "solver/dense_cholesky.hpp"
#include <Eigen/Dense>
#include <gtest/gtest.h>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

using namespace thicken;

namespace {

// A symmetric positive definite n × n matrix: small random couplings and a diagonal graded
// from 10⁻² to 10⁴ (condition about 10⁶).
Eigen::MatrixXd graded_spd(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::MatrixXd A(n, n);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i <= j; ++i) A(i, j) = A(j, i) = 1e-3 * u(rng);
  for (int i = 0; i < n; ++i) A(i, i) = 1e-3 * n + std::pow(10.0, -2.0 + 6.0 * i / n);
  return A;
}

// A stored column-major with leading dimension ld ≥ n.
std::vector<double> stored(const Eigen::MatrixXd& A, int ld) {
  const int n = static_cast<int>(A.rows());
  std::vector<double> a(static_cast<std::size_t>(ld) * n, 0.0);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) a[i + static_cast<std::size_t>(ld) * j] = A(i, j);
  return a;
}

Eigen::MatrixXd upper_of(const std::vector<double>& a, int n, int ld) {
  Eigen::MatrixXd U = Eigen::MatrixXd::Zero(n, n);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i <= j; ++i) U(i, j) = a[i + static_cast<std::size_t>(ld) * j];
  return U;
}

}  // namespace

TEST(DenseCholesky, FactorisesAcrossItsBlocksToRoundOff) {
  for (const int n : {1, 5, 63, 64, 65, 130, 200}) {
    for (const int extra : {0, 7}) {  // the leading dimension n, and above it
      const Eigen::MatrixXd A = graded_spd(n, 10 + n);
      const int ld = n + extra;
      std::vector<double> a = stored(A, ld);
      DenseCholesky f;
      ASSERT_EQ(f.factorise(n, a.data(), ld), 0) << "n = " << n;
      const Eigen::MatrixXd U = upper_of(a, n, ld);
      EXPECT_LT((U.transpose() * U - A).norm(), 1e-14 * A.norm()) << "n = " << n << ", ld = " << ld;
      // The strict lower triangle is neither read nor written.
      for (int j = 0; j < n; ++j)
        for (int i = j + 1; i < n; ++i) ASSERT_EQ(a[i + static_cast<std::size_t>(ld) * j], A(i, j));
    }
  }
}

TEST(DenseCholesky, SolvesWithTheFactorAndItsTransposeByBlocks) {
  for (const int n : {40, 64, 150, 200}) {
    const Eigen::MatrixXd A = graded_spd(n, 3);
    std::vector<double> a = stored(A, n);
    DenseCholesky f;
    ASSERT_EQ(f.factorise(n, a.data(), n), 0);
    const Eigen::MatrixXd U = upper_of(a, n, n);
    const int columns = 9, ldx = n + 3;
    const Eigen::MatrixXd B = Eigen::MatrixXd::Random(n, columns);
    for (const bool transposed : {true, false}) {
      std::vector<double> x(static_cast<std::size_t>(ldx) * columns, 0.0);
      for (int c = 0; c < columns; ++c)
        for (int i = 0; i < n; ++i) x[i + static_cast<std::size_t>(ldx) * c] = B(i, c);
      if (transposed) f.solve_transposed(n, columns, a.data(), n, x.data(), ldx);
      else f.solve(n, columns, a.data(), n, x.data(), ldx);
      Eigen::MatrixXd X(n, columns);
      for (int c = 0; c < columns; ++c)
        for (int i = 0; i < n; ++i) X(i, c) = x[i + static_cast<std::size_t>(ldx) * c];
      const Eigen::MatrixXd exact = transposed ? Eigen::MatrixXd(U.transpose().triangularView<Eigen::Lower>().solve(B))
                                               : Eigen::MatrixXd(U.triangularView<Eigen::Upper>().solve(B));
      EXPECT_LT((X - exact).norm(), 1e-12 * exact.norm()) << "n = " << n << (transposed ? ", U⁻ᵀ" : ", U⁻¹");
    }
  }
}

TEST(DenseCholesky, NamesTheFailingPivotAsPotrfDoes) {
  const int n = 200;
  // (the diagonal entry made bad, the 1-based column potrf would name)
  const std::vector<std::pair<int, double>> cases = {
      {0, 0.0}, {70, -1.0}, {150, -5.0}, {199, -1e-3}, {70, std::numeric_limits<double>::quiet_NaN()}};
  for (const auto& [at, value] : cases) {
    Eigen::MatrixXd A = graded_spd(n, 5);
    A(at, at) = value;
    std::vector<double> a = stored(A, n);
    DenseCholesky f;
    EXPECT_EQ(f.factorise(n, a.data(), n), at + 1) << "diagonal " << at << " set to " << value;
  }
}

TEST(DenseCholesky, InterleavedSolvesSolveTheSystem) {
  const int n = 150;
  const Eigen::MatrixXd A = graded_spd(n, 8);
  std::vector<double> a = stored(A, n);
  DenseCholesky f;
  ASSERT_EQ(f.factorise(n, a.data(), n), 0);
  for (const int M : {1, 2, 4}) {
    const Eigen::MatrixXd B = Eigen::MatrixXd::Random(n, M);
    std::vector<double> x(static_cast<std::size_t>(n) * M);
    for (int u = 0; u < n; ++u)
      for (int c = 0; c < M; ++c) x[M * u + c] = B(u, c);
    solve_dense_interleaved(n, a.data(), x.data(), M);
    Eigen::MatrixXd X(n, M);
    for (int u = 0; u < n; ++u)
      for (int c = 0; c < M; ++c) X(u, c) = x[M * u + c];
    EXPECT_LT((A * X - B).norm(), 1e-12 * B.norm()) << M << " columns";
  }
}
