// The dense Cholesky kernels (solver/dense_cholesky.cpp) of the supernodes and the separator:
// the blocked factorisation gives UᵀU = A to round-off for sizes below, at and across its
// 64-column blocks and with a leading dimension above n, on a matrix whose condition is about
// 10⁶; the blocked U⁻ᵀ X equals a triangular solve; a pivot that is not positive, or not
// finite, is named as LAPACK's potrf names it (1-based); a front's forward and backward halves
// of 1, 2 and 4 interleaved columns, from a double or a single-precision U, match triangular
// solves, and with the whole U they solve A x = b.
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

TEST(DenseCholesky, SolvesWithTheTransposedFactorByBlocks) {
  for (const int n : {40, 64, 150, 200}) {
    const Eigen::MatrixXd A = graded_spd(n, 3);
    std::vector<double> a = stored(A, n);
    DenseCholesky f;
    ASSERT_EQ(f.factorise(n, a.data(), n), 0);
    const Eigen::MatrixXd U = upper_of(a, n, n);
    const int columns = 9, ldx = n + 3;
    Eigen::MatrixXd B = Eigen::MatrixXd::Random(n, columns);
    std::vector<double> x(static_cast<std::size_t>(ldx) * columns, 0.0);
    for (int c = 0; c < columns; ++c)
      for (int i = 0; i < n; ++i) x[i + static_cast<std::size_t>(ldx) * c] = B(i, c);
    f.solve_transposed(n, columns, a.data(), n, x.data(), ldx);
    Eigen::MatrixXd X(n, columns);
    for (int c = 0; c < columns; ++c)
      for (int i = 0; i < n; ++i) X(i, c) = x[i + static_cast<std::size_t>(ldx) * c];
    const Eigen::MatrixXd exact = U.transpose().triangularView<Eigen::Lower>().solve(B);
    EXPECT_LT((X - exact).norm(), 1e-12 * exact.norm()) << "n = " << n;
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

// A front's two halves, its U's first p rows (p < n: a front with p own unknowns) or all of them
// (p = n: a whole solve), read in double or in single precision, against Eigen's triangular
// solves with the same (rounded) U.
TEST(DenseCholesky, FrontSolvesByHalvesMatchTriangularSolves) {
  const int n = 150;
  const Eigen::MatrixXd A = graded_spd(n, 8);
  std::vector<double> a = stored(A, n);
  DenseCholesky f;
  ASSERT_EQ(f.factorise(n, a.data(), n), 0);
  for (const int p : {n, 100, 37}) {
    // U's first p rows over n columns (a front's U_oo and U_or), column-major, ld = p.
    std::vector<double> u(static_cast<std::size_t>(p) * n, 0.0);
    std::vector<float> uf(u.size(), 0.0f);
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < std::min(p, j + 1); ++i) {
        const std::size_t at = i + static_cast<std::size_t>(p) * j;
        u[at] = a[i + static_cast<std::size_t>(n) * j];
        uf[at] = static_cast<float>(u[at]);
      }
    for (const bool single : {false, true}) {
      Eigen::MatrixXd U = Eigen::MatrixXd::Zero(p, n);
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < std::min(p, j + 1); ++i)
          U(i, j) = single ? double(uf[i + static_cast<std::size_t>(p) * j]) : u[i + static_cast<std::size_t>(p) * j];
      const Eigen::MatrixXd Uoo = U.leftCols(p), Uor = U.rightCols(n - p);
      for (const int M : {1, 2, 4}) {
        const Eigen::MatrixXd B = Eigen::MatrixXd::Random(n, M);
        std::vector<double> x(static_cast<std::size_t>(n) * M);
        for (int r = 0; r < n; ++r)
          for (int c = 0; c < M; ++c) x[M * r + c] = B(r, c);
        auto as_matrix = [&] {
          Eigen::MatrixXd X(n, M);
          for (int r = 0; r < n; ++r)
            for (int c = 0; c < M; ++c) X(r, c) = x[M * r + c];
          return X;
        };
        const std::string what =
            "p = " + std::to_string(p) + ", " + std::to_string(M) + " columns" + (single ? ", single" : "");
        // forward: y_o = U_oo⁻ᵀ b_o, b_r − U_orᵀ y_o
        if (single) front_forward(n, p, uf.data(), p, x.data(), M);
        else front_forward(n, p, u.data(), p, x.data(), M);
        Eigen::MatrixXd expected(n, M);
        expected.topRows(p) = Uoo.transpose().triangularView<Eigen::Lower>().solve(B.topRows(p));
        expected.bottomRows(n - p) = B.bottomRows(n - p) - Uor.transpose() * expected.topRows(p);
        EXPECT_LT((as_matrix() - expected).norm(), 1e-12 * expected.norm()) << "forward, " << what;
        // backward from there: x_o = U_oo⁻¹ (y_o − U_or x_r), x_r unchanged
        if (single) front_backward(n, p, uf.data(), p, x.data(), M);
        else front_backward(n, p, u.data(), p, x.data(), M);
        Eigen::MatrixXd back = expected;
        back.topRows(p) =
            Uoo.triangularView<Eigen::Upper>().solve(expected.topRows(p) - Uor * expected.bottomRows(n - p));
        EXPECT_LT((as_matrix() - back).norm(), 1e-12 * back.norm()) << "backward, " << what;
        if (p == n && !single) {  // a whole solve: A x = b
          EXPECT_LT((A * as_matrix() - B).norm(), 1e-12 * B.norm()) << what;
        }
      }
    }
  }
}
