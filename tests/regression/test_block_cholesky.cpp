// thicken's block Cholesky (solver/block_cholesky.cpp), the default factorisation on one rank:
// its symbolic factorisation predicts exactly the fill of a dense elimination, its solve equals
// a dense Cholesky solve to round-off, several columns in one pass equal single solves, the
// two-column product equals the dense one, a matrix that is not positive definite names its
// pivot row, with a separator it leaves the separator's Schur complement, supernodes (dense
// panels factorised by LAPACK and BLAS) give the same factor, and as a PETSc
// preconditioner it
// solves an SBAIJ matrix, refactorises a changed pattern when told, and fails KSP cleanly; with
// a lagged factor the resistance solver's lockstep CG for two systems gives the iterates of two
// separate CG solves; a single-precision copy of L serves the passes that ask for it.
#include "solver/block_cholesky.hpp"
#include "thicken/drag.hpp"
#include "thicken/lubrication.hpp"
#include "solver/ordering.hpp"
#include "solver/thicken_pc.hpp"
#include "thicken/petsc_solver.hpp"
#include "../support/lockstep_comparison.hpp"
#include <chrono>
#include <Eigen/Dense>
#include <gtest/gtest.h>
#include <algorithm>
#include <pthread.h>
#include <thread>
#include <csignal>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <random>
#include <set>
#include <vector>

using namespace thicken;

namespace {

// A random SPD matrix of n 3×3 blocks: random pairs (i, j) coupled by [K −K; −K K] with K SPD,
// plus a positive diagonal; as upper-triangle block CSR (diagonal first) with column-major
// block values, and dense.
struct BlockMatrix {
  int n;
  std::vector<PetscInt> ia, ja;
  std::vector<double> values;
  Eigen::MatrixXd dense;
};

BlockMatrix random_matrix(int n, int pairs, unsigned seed, double drag = 0.5) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  BlockMatrix m{n, {}, {}, {}, Eigen::MatrixXd::Zero(3 * n, 3 * n)};
  for (int i = 0; i < n; ++i) m.dense.block<3, 3>(3 * i, 3 * i) += drag * Eigen::Vector3d(1, 2, 0.5).asDiagonal();
  std::set<std::pair<int, int>> bonds;
  while (static_cast<int>(bonds.size()) < pairs) {
    const int i = rng() % n, j = rng() % n;
    if (i != j) bonds.insert({std::min(i, j), std::max(i, j)});
  }
  for (const auto& [i, j] : bonds) {
    Eigen::Matrix3d g;
    for (int e = 0; e < 9; ++e) g(e / 3, e % 3) = u(rng);
    const Eigen::Matrix3d k = g * g.transpose() + 0.1 * Eigen::Matrix3d::Identity();
    m.dense.block<3, 3>(3 * i, 3 * i) += k;
    m.dense.block<3, 3>(3 * j, 3 * j) += k;
    m.dense.block<3, 3>(3 * i, 3 * j) -= k;
    m.dense.block<3, 3>(3 * j, 3 * i) -= k;
  }
  m.ia.push_back(0);
  for (int r = 0; r < n; ++r) {
    for (int c = r; c < n; ++c) {
      if (c != r && !bonds.count({r, c})) continue;
      m.ja.push_back(c);
      for (int b = 0; b < 3; ++b)
        for (int a = 0; a < 3; ++a) m.values.push_back(m.dense(3 * r + a, 3 * c + b));
    }
    m.ia.push_back(static_cast<PetscInt>(m.ja.size()));
  }
  return m;
}

// Strictly lower blocks of each column of L by symbolic elimination of the dense block graph.
std::vector<long> dense_column_fill(const BlockMatrix& m) {
  std::vector<std::vector<bool>> nz(m.n, std::vector<bool>(m.n, false));
  for (int r = 0; r < m.n; ++r)
    for (PetscInt s = m.ia[r]; s < m.ia[r + 1]; ++s) nz[m.ja[s]][r] = nz[r][m.ja[s]] = true;
  std::vector<long> count(m.n, 0);
  for (int k = 0; k < m.n; ++k)
    for (int i = k + 1; i < m.n; ++i) {
      if (!nz[i][k]) continue;
      ++count[k];
      for (int j = k + 1; j < i; ++j)
        if (nz[j][k]) nz[i][j] = nz[j][i] = true;
    }
  return count;
}

Eigen::VectorXd right_hand_side(int size, double phase) {
  Eigen::VectorXd b(size);
  for (int i = 0; i < size; ++i) b[i] = std::sin(phase + 0.37 * i) + 0.1;
  return b;
}

Mat sbaij(const BlockMatrix& m) {
  Mat A;
  std::vector<PetscInt> per_row(m.n);
  for (int r = 0; r < m.n; ++r) per_row[r] = m.ia[r + 1] - m.ia[r];
  MatCreateSeqSBAIJ(PETSC_COMM_SELF, 3, 3 * m.n, 3 * m.n, 0, per_row.data(), &A);
  for (int r = 0; r < m.n; ++r)
    for (PetscInt s = m.ia[r]; s < m.ia[r + 1]; ++s) {
      const PetscInt c = m.ja[s];
      double v[9];  // row-major for MatSetValuesBlocked
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) v[3 * a + b] = m.dense(3 * r + a, 3 * c + b);
      MatSetValuesBlocked(A, 1, &r, 1, &c, v, INSERT_VALUES);
    }
  MatAssemblyBegin(A, MAT_FINAL_ASSEMBLY);
  MatAssemblyEnd(A, MAT_FINAL_ASSEMBLY);
  return A;
}

}  // namespace

// With the last blocks a separator (the subdomain Cholesky's local factor), factorise leaves
// their Schur complement A_SS − A_SI A_II⁻¹ A_IS, and forward, a dense solve with it and
// backward solve A x = b.
TEST(BlockCholesky, WithASeparatorLeavesItsSchurComplementAndSolvesInTwoHalves) {
  for (unsigned seed : {4u, 5u}) {
    const BlockMatrix m = random_matrix(40, 90, seed);
    const int interior = 31, s = 3 * (m.n - interior), i = 3 * interior;
    for (const int supernode : {0, 3}) {  // the interior by blocks, or in supernodes
      BlockCholesky f;
      f.set_supernodes(supernode, 3);
      f.analyse(m.n, m.ia.data(), m.ja.data(), interior);
      EXPECT_EQ(f.interior(), interior);
      if (supernode > 0) {
        EXPECT_GE(f.supernodes(), 1) << "seed " << seed;
      }
      ASSERT_EQ(f.factorise(m.values.data()), -1);
      const Eigen::MatrixXd A_II = m.dense.topLeftCorner(i, i), A_IS = m.dense.topRightCorner(i, s);
      const Eigen::MatrixXd schur = m.dense.bottomRightCorner(s, s) - A_IS.transpose() * A_II.llt().solve(A_IS);
      const Eigen::Map<const Eigen::MatrixXd> computed(f.separator_schur().data(), s, s);
      const Eigen::MatrixXd upper = computed.triangularView<Eigen::Upper>();
      const Eigen::MatrixXd expected = schur.triangularView<Eigen::Upper>();
      EXPECT_LT((upper - expected).norm(), 1e-12 * expected.norm()) << "seed " << seed << ", supernodes from " << supernode;
      const Eigen::VectorXd b = right_hand_side(3 * m.n, seed);
      Eigen::VectorXd x = b;
      f.forward(x.data(), 1);
      x.tail(s) = schur.llt().solve(Eigen::VectorXd(x.tail(s)));
      f.backward(x.data(), 1);
      const Eigen::VectorXd exact = m.dense.llt().solve(b);
      EXPECT_LT((x - exact).norm(), 1e-12 * exact.norm()) << "seed " << seed << ", supernodes from " << supernode;
      EXPECT_THROW(f.solve(x.data(), 1), SolveError);  // a whole solve needs the separator's
      std::vector<double> two(2 * x.size());
      EXPECT_THROW(f.solve_one_of_two(two.data(), 0), SolveError);
    }
  }
}

// The single-precision copy of L (set_single_precision_from): a pass asked for it reads
// it, so its solution differs from the double one by float round-off (above 10⁻¹², under
// 10⁻⁵), and is as accurate; a full pass, or one without the copy, is the double factor's,
// bit for bit. The copy is written wherever L is (blocks, the supernodes' panels, a
// separator's rows) and again at each factorisation.
TEST(BlockCholesky, ASinglePrecisionCopyServesThePassesThatAskForIt) {
  using P = BlockCholesky::Precision;
  BlockMatrix m = random_matrix(40, 90, 4);
  const int interior = 31, s = 3 * (m.n - interior), i = 3 * interior;
  for (const bool separator : {false, true})
    for (const int supernode : {0, 3}) {
      const std::string what = std::string(separator ? "with" : "without") + " a separator, supernodes from " +
                               std::to_string(supernode);
      BlockCholesky single, plain;
      single.set_single_precision_from(0);
      for (BlockCholesky* f : {&single, &plain}) {
        f->set_supernodes(supernode, 3);
        f->analyse(m.n, m.ia.data(), m.ja.data(), separator ? interior : -1);
      }
      ASSERT_TRUE(single.has_single_precision());
      ASSERT_FALSE(plain.has_single_precision());
      if (supernode > 0) {
        ASSERT_GE(single.supernodes(), 1) << what;
      }
      for (const double shift : {0.0, 0.7}) {  // a second factorisation refreshes the copy
        for (int r = 0; r < m.n; ++r) m.values[9 * m.ia[r]] += shift, m.dense(3 * r, 3 * r) += shift;
        ASSERT_EQ(single.factorise(m.values.data()), -1);
        ASSERT_EQ(plain.factorise(m.values.data()), -1);
        const Eigen::VectorXd b = right_hand_side(3 * m.n, 1 + shift), exact = m.dense.llt().solve(b);
        Eigen::MatrixXd schur;
        if (separator) {
          const Eigen::MatrixXd A_II = m.dense.topLeftCorner(i, i), A_IS = m.dense.topRightCorner(i, s);
          schur = m.dense.bottomRightCorner(s, s) - A_IS.transpose() * A_II.llt().solve(A_IS);
        }
        // Two interleaved columns, b and 2b, as the lockstep CG's.
        auto solve = [&](const BlockCholesky& f, P p) {
          std::vector<double> x(6 * m.n);
          for (int u = 0; u < 3 * m.n; ++u) x[2 * u] = b[u], x[2 * u + 1] = 2 * b[u];
          if (!separator) {
            f.solve(x.data(), 2, p);
            return x;
          }
          f.forward(x.data(), 2, p);
          for (int c = 0; c < 2; ++c) {
            Eigen::VectorXd xs(s);
            for (int u = 0; u < s; ++u) xs[u] = x[2 * (i + u) + c];
            xs = schur.llt().solve(xs);
            for (int u = 0; u < s; ++u) x[2 * (i + u) + c] = xs[u];
          }
          f.backward(x.data(), 2, p);
          return x;
        };
        auto distance = [&](const std::vector<double>& x, int c, const Eigen::VectorXd& y) {
          double d = 0;
          for (int u = 0; u < 3 * m.n; ++u) d += std::pow(x[2 * u + c] - (c + 1) * y[u], 2);
          return std::sqrt(d) / ((c + 1) * y.norm());
        };
        const std::vector<double> full = solve(plain, P::full), in_single = solve(single, P::single);
        EXPECT_EQ(solve(single, P::full), full) << what;
        EXPECT_EQ(solve(plain, P::single), full) << what;
        for (int c = 0; c < 2; ++c) {
          EXPECT_LT(distance(full, c, exact), 1e-12) << what;
          const double d = distance(in_single, c, exact);
          EXPECT_GT(d, 1e-12) << what << ": the pass read the double factor";
          EXPECT_LT(d, 1e-5) << what << ", shift " << shift;
        }
        if (!separator) {  // one column of two
          std::vector<double> x(6 * m.n, 0.0);
          for (int u = 0; u < 3 * m.n; ++u) x[2 * u + 1] = b[u];
          single.solve_one_of_two(x.data(), 1, P::single);
          Eigen::VectorXd y(3 * m.n);
          for (int u = 0; u < 3 * m.n; ++u) y[u] = x[2 * u + 1];
          EXPECT_GT((y - exact).norm(), 1e-12 * exact.norm());
          EXPECT_LT((y - exact).norm(), 1e-5 * exact.norm());
        }
      }
      BlockCholesky above;  // a threshold above the factor's size keeps no copy
      above.set_single_precision_from(plain.factor_blocks() + 1);
      above.analyse(m.n, m.ia.data(), m.ja.data(), separator ? interior : -1);
      EXPECT_FALSE(above.has_single_precision());
      above.set_single_precision_from(plain.factor_blocks());
      above.analyse(m.n, m.ia.data(), m.ja.data(), separator ? interior : -1);
      EXPECT_TRUE(above.has_single_precision());
    }
}

// A separator is the dense top of a rank's factor, so its rows count towards the supernodes'
// threshold like the interior's longest chain: 20 separator rows turn them on from 20, not
// from 21 (the sparse interior's chains are shorter).
TEST(BlockCholesky, ASeparatorCountsAsTheTopForTheSupernodes) {
  const BlockMatrix m = random_matrix(40, 30, 4);
  const int interior = 20;
  for (const int root : {20, 21}) {
    BlockCholesky f;
    f.set_supernodes(1, root);
    f.analyse(m.n, m.ia.data(), m.ja.data(), interior);
    if (root == 21) EXPECT_EQ(f.supernodes(), 0) << "the interior alone has a chain of 21 rows or more";
    else EXPECT_GE(f.supernodes(), 1);
  }
}

TEST(BlockCholesky, FillIsThatOfADenseEliminationAndTheSolveThatOfADenseCholesky) {
  for (unsigned seed : {1u, 2u, 3u}) {
    const BlockMatrix m = random_matrix(40, 70, seed);
    BlockCholesky f;
    f.analyse(m.n, m.ia.data(), m.ja.data());
    const std::vector<long> fill = dense_column_fill(m);
    EXPECT_EQ(f.factor_blocks(), std::accumulate(fill.begin(), fill.end(), 0L)) << "seed " << seed;
    // The factorisation's work per block of L: Σ c² / Σ c, c a column's blocks with its diagonal.
    double blocks = 0, work = 0;
    for (long c : fill) blocks += c + 1, work += (c + 1.0) * (c + 1.0);
    EXPECT_NEAR(f.factor_work_per_block(), work / blocks, 1e-12 * work / blocks) << "seed " << seed;
    EXPECT_GT(f.factor_work_per_block(), 2.0) << "seed " << seed;
    ASSERT_EQ(f.factorise(m.values.data()), -1);
    const Eigen::VectorXd b = right_hand_side(3 * m.n, seed);
    Eigen::VectorXd x = b;
    f.solve(x.data(), 1);
    const Eigen::VectorXd exact = m.dense.llt().solve(b);
    EXPECT_LT((x - exact).norm(), 1e-12 * exact.norm()) << "seed " << seed;
    EXPECT_LT((m.dense * x - b).norm(), 1e-13 * b.norm()) << "seed " << seed;
  }
}

TEST(BlockCholesky, SeveralColumnsInOnePassEqualSingleSolves) {
  const BlockMatrix m = random_matrix(60, 120, 7);
  BlockCholesky f;
  f.analyse(m.n, m.ia.data(), m.ja.data());
  ASSERT_EQ(f.factorise(m.values.data()), -1);
  const int unknowns = 3 * m.n;
  for (int columns = 2; columns <= 4; ++columns) {
    std::vector<Eigen::VectorXd> single, b;
    for (int c = 0; c < columns; ++c) {
      b.push_back(right_hand_side(unknowns, c));
      single.push_back(b.back());
      f.solve(single[c].data(), 1);
    }
    // Separate vectors (any count up to 4), and interleaved (1, 2 or 4).
    std::vector<Eigen::VectorXd> x(columns, Eigen::VectorXd::Zero(unknowns));
    const double* bc[4];
    double* xc[4];
    for (int c = 0; c < columns; ++c) bc[c] = b[c].data(), xc[c] = x[c].data();
    f.solve(bc, xc, columns);
    std::vector<double> together(unknowns * columns);
    for (int c = 0; c < columns; ++c)
      for (int u = 0; u < unknowns; ++u) together[columns * u + c] = b[c][u];
    if (columns != 3) f.solve(together.data(), columns);
    else EXPECT_THROW(f.solve(together.data(), columns), SolveError);
    for (int c = 0; c < columns; ++c)
      for (int u = 0; u < unknowns; ++u) {
        EXPECT_NEAR(x[c][u], single[c][u], 1e-14 * single[c].norm()) << columns << " columns, column " << c;
        if (columns != 3) {
          EXPECT_NEAR(together[columns * u + c], single[c][u], 1e-14 * single[c].norm())
              << columns << " interleaved columns, column " << c;
        }
      }
  }
  // One column of two interleaved ones, the other left as it was.
  for (int c = 0; c < 2; ++c) {
    const Eigen::VectorXd b = right_hand_side(unknowns, 5 + c);
    Eigen::VectorXd single = b;
    f.solve(single.data(), 1);
    std::vector<double> pair(2 * unknowns);
    for (int u = 0; u < unknowns; ++u) pair[2 * u + c] = b[u], pair[2 * u + 1 - c] = u;
    f.solve_one_of_two(pair.data(), c);
    for (int u = 0; u < unknowns; ++u) {
      EXPECT_NEAR(pair[2 * u + c], single[u], 1e-14 * single.norm()) << "column " << c << " of two";
      EXPECT_EQ(pair[2 * u + 1 - c], u) << "the other column";
    }
  }
  EXPECT_THROW(f.solve_one_of_two(nullptr, 2), SolveError);
  const BlockCholesky unfactorised;
  EXPECT_THROW(unfactorised.solve(nullptr, 1), SolveError);
  EXPECT_THROW(unfactorised.solve_one_of_two(nullptr, 0), SolveError);
  const double* five[5] = {};
  double* out[5] = {};
  EXPECT_THROW(f.solve(five, out, 5), SolveError);
}

TEST(BlockCholesky, TheTwoColumnProductIsThatOfTheDenseMatrix) {
  const BlockMatrix m = random_matrix(45, 80, 13);
  const Eigen::VectorXd x0 = right_hand_side(3 * m.n, 0.2), x1 = right_hand_side(3 * m.n, 1.7);
  // Interleaved, unknown u of column c at [2u + c]; y starts as garbage, which it overwrites.
  std::vector<double> x(6 * m.n), y(6 * m.n, 1e300);
  for (int u = 0; u < 3 * m.n; ++u) x[2 * u] = x0[u], x[2 * u + 1] = x1[u];
  multiply_symmetric_blocks(m.n, m.ia.data(), m.ja.data(), m.values.data(), x.data(), y.data());
  Eigen::VectorXd y0(3 * m.n), y1(3 * m.n);
  for (int u = 0; u < 3 * m.n; ++u) y0[u] = y[2 * u], y1[u] = y[2 * u + 1];
  const Eigen::VectorXd exact0 = m.dense * x0, exact1 = m.dense * x1;
  EXPECT_LT((y0 - exact0).norm(), 1e-14 * exact0.norm());
  EXPECT_LT((y1 - exact1).norm(), 1e-14 * exact1.norm());
  // One column (the resistance solver's MatMult on one rank).
  Eigen::VectorXd one = Eigen::VectorXd::Constant(3 * m.n, 1e300);
  multiply_symmetric_blocks(m.n, m.ia.data(), m.ja.data(), m.values.data(), x1.data(), one.data(), 1);
  EXPECT_LT((one - exact1).norm(), 1e-14 * exact1.norm());
  EXPECT_THROW(multiply_symmetric_blocks(m.n, m.ia.data(), m.ja.data(), m.values.data(), x1.data(), one.data(), 3),
               SolveError);
}

TEST(BlockCholesky, AMatrixThatIsNotPositiveDefiniteNamesItsPivotRow) {
  BlockMatrix m = random_matrix(30, 50, 11);
  BlockCholesky f;
  f.analyse(m.n, m.ia.data(), m.ja.data());
  ASSERT_EQ(f.factorise(m.values.data()), -1);
  // Block row 17's rotation loses its drag and much more: the first pivot block that is not
  // positive definite is that row's.
  m.values[9 * m.ia[17] + 8] -= 100;
  EXPECT_EQ(f.factorise(m.values.data()), 17);
  EXPECT_NE(f.failure().find("block row 17 of 30 is not positive definite"), std::string::npos) << f.failure();
  // A NaN fails too, and a good matrix after it factorises again.
  m.values[9 * m.ia[17] + 8] += 100;
  const double good = m.values[9 * m.ia[3]];
  m.values[9 * m.ia[3]] = std::nan("");
  EXPECT_EQ(f.factorise(m.values.data()), 3);
  m.values[9 * m.ia[3]] = good;
  ASSERT_EQ(f.factorise(m.values.data()), -1);
  EXPECT_EQ(f.failure(), "");
  Eigen::VectorXd x = right_hand_side(3 * m.n, 0.3);
  const Eigen::VectorXd b = x;
  f.solve(x.data(), 1);
  EXPECT_LT((m.dense * x - b).norm(), 1e-13 * b.norm());
}

// Supernodes (chains of the elimination tree and the rows above them, factorised as dense
// panels by LAPACK/BLAS, here from chains of 4 rows when the longest has 4): the factor has the
// same pattern, the solves agree with the block elimination's to round-off, a failing pivot
// names the same row inside a supernode, at its top and among the rows eliminated by blocks,
// and a NaN leaves nothing behind in the panels for the next factorisation.
TEST(BlockCholesky, SupernodesGiveTheFactorOfTheBlockElimination) {
  for (unsigned seed : {1u, 2u, 4u}) {
    BlockMatrix m = random_matrix(60, 80, seed);
    BlockCholesky blocks, panels;
    blocks.set_supernodes(0, 0);
    panels.set_supernodes(4, 4);
    blocks.analyse(m.n, m.ia.data(), m.ja.data());
    panels.analyse(m.n, m.ia.data(), m.ja.data());
    EXPECT_EQ(panels.factor_blocks(), blocks.factor_blocks());
    EXPECT_EQ(blocks.supernodes(), 0);
    EXPECT_GE(panels.supernodes(), 2) << "seed " << seed;
    EXPECT_LT(panels.supernode_rows(), m.n - 10) << "seed " << seed;  // rows eliminated by blocks too
    std::printf("[measured] seed %u: %d supernodes, %d of %d block rows\n", seed, panels.supernodes(),
                panels.supernode_rows(), m.n);
    ASSERT_EQ(blocks.factorise(m.values.data()), -1);
    ASSERT_EQ(panels.factorise(m.values.data()), -1);
    const Eigen::VectorXd b = right_hand_side(3 * m.n, seed);
    auto check_solve = [&](const char* when) {
      Eigen::VectorXd x = b, y = b;
      blocks.solve(x.data(), 1);
      panels.solve(y.data(), 1);
      EXPECT_LT((x - y).norm(), 1e-12 * x.norm()) << "seed " << seed << when;
      EXPECT_LT((m.dense * y - b).norm(), 1e-13 * b.norm()) << "seed " << seed << when;
    };
    check_solve("");
    // A row's rotational drag made negative, in turn: the last row (the top supernode), a row
    // in the middle (in a supernode or not) and the first.
    for (const int row : {m.n - 1, m.n / 2, 0}) {
      double& drag = m.values[9 * m.ia[row] + 8];
      drag -= 1e3;
      EXPECT_EQ(blocks.factorise(m.values.data()), row);
      EXPECT_EQ(panels.factorise(m.values.data()), row) << "seed " << seed;
      EXPECT_EQ(panels.failure(), blocks.failure());
      drag += 1e3;
    }
    ASSERT_EQ(panels.factorise(m.values.data()), -1);
    check_solve(", after failures");
    double& drag = m.values[9 * m.ia[m.n - 1] + 4];  // in the top supernode
    const double kept = drag;
    drag = std::nan("");
    EXPECT_EQ(blocks.factorise(m.values.data()), m.n - 1);
    EXPECT_EQ(panels.factorise(m.values.data()), m.n - 1) << "seed " << seed;  // LAPACK's potrf passes a NaN
    drag = kept;
    ASSERT_EQ(blocks.factorise(m.values.data()), -1);
    ASSERT_EQ(panels.factorise(m.values.data()), -1);
    check_solve(", after a NaN");
  }
}

// Timing only (run with --gtest_also_run_disabled_tests): square lattices (side 100, 200, 320)
// with diagonal bonds in nested-dissection order, factorised by blocks and with the default
// supernodes, alternately; then the passes with the double factor and its single-precision
// copy, alternately.
TEST(BlockCholesky, DISABLED_SupernodeTiming) {
  for (const int side : {100, 200, 320}) {
  const int n = side * side;
  std::vector<PairIndex> bonds;
  for (int y = 0; y < side; ++y)
    for (int x = 0; x < side; ++x) {
      const int p = x + side * y;
      if (x + 1 < side) bonds.emplace_back(p, p + 1);
      if (y + 1 < side) bonds.emplace_back(p, p + side);
      if (x + 1 < side && y + 1 < side) bonds.emplace_back(p, p + side + 1);
    }
  const std::vector<int> at = nested_dissection(n, bonds);
  std::vector<std::vector<int>> upper(n);
  for (int k = 0; k < n; ++k) upper[k].push_back(k);
  for (const auto& [i, j] : bonds) upper[std::min(at[i], at[j])].push_back(std::max(at[i], at[j]));
  std::vector<PetscInt> ia(1, 0), ja;
  std::vector<double> values;
  for (int r = 0; r < n; ++r) {
    std::sort(upper[r].begin(), upper[r].end());
    for (int c : upper[r]) {
      ja.push_back(c);
      const double d = c == r ? 20.0 : -1.0;  // diagonally dominant
      for (int e = 0; e < 9; ++e) values.push_back(e % 4 == 0 ? d : 0.01 * (c == r ? 1 : -1));
    }
    ia.push_back(static_cast<PetscInt>(ja.size()));
  }
  BlockCholesky blocks, panels;
  blocks.set_supernodes(0, 0);
  panels.set_single_precision_from(0);
  blocks.analyse(n, ia.data(), ja.data());
  panels.analyse(n, ia.data(), ja.data());
  double best[2] = {1e9, 1e9};
  for (int rep = 0; rep < 6; ++rep)
    for (int k = 0; k < 2; ++k) {
      const auto t0 = std::chrono::steady_clock::now();
      ASSERT_EQ((k ? panels : blocks).factorise(values.data()), -1);
      best[k] = std::min(best[k], std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
  // A two-column pass (forward and backward sweeps), as the lockstep CG makes it, and one
  // column of two, reading the double factor and its single-precision copy in turn.
  std::vector<double> x(6 * static_cast<std::size_t>(n));
  double pass[2][2] = {{1e9, 1e9}, {1e9, 1e9}};  // [single][one column]
  using P = BlockCholesky::Precision;
  for (int rep = 0; rep < 20; ++rep)
    for (int k = 0; k < 4; ++k) {
      const bool single = k & 1, one = k & 2;
      std::fill(x.begin(), x.end(), 1.0);
      const auto t0 = std::chrono::steady_clock::now();
      if (one) panels.solve_one_of_two(x.data(), 1, single ? P::single : P::full);
      else panels.solve(x.data(), 2, single ? P::single : P::full);
      double& t = pass[single][one ? 1 : 0];
      t = std::min(t, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
  std::printf("[ timing   ] %d-block lattice: factorisation %.1f ms by blocks, %.1f ms with %d supernodes (%d rows); "
              "over its %ld blocks a two-column pass %.2f ms (single precision %.2f), one column of two %.2f (%.2f)\n",
              n, 1e3 * best[0], 1e3 * best[1], panels.supernodes(), panels.supernode_rows(), panels.factor_blocks(),
              1e3 * pass[0][0], 1e3 * pass[1][0], 1e3 * pass[0][1], 1e3 * pass[1][1]);
  }
}

TEST(BlockCholesky, AsAPreconditionerItSolvesSbaijAndFailsKspCleanly) {
  const BlockMatrix m = random_matrix(50, 90, 5);
  Mat A = sbaij(m);
  KSP ksp;
  KSPCreate(PETSC_COMM_SELF, &ksp);
  KSPSetType(ksp, KSPPREONLY);
  PC pc;
  KSPGetPC(ksp, &pc);
  register_thicken_pc();  // the registered PC type "thicken" with its block Cholesky kernel
  PCSetType(pc, kThickenPC);
  ThickenPC& f = *thicken_pc(pc);
  f.use(ThickenPC::Kernel::block);
  KSPSetOperators(ksp, A, A);
  Vec b, x;
  MatCreateVecs(A, &x, &b);
  const Eigen::VectorXd rhs = right_hand_side(3 * m.n, 0.9);
  for (int i = 0; i < 3 * m.n; ++i) VecSetValue(b, i, rhs[i], INSERT_VALUES);
  VecAssemblyBegin(b);
  VecAssemblyEnd(b);
  ASSERT_EQ(KSPSolve(ksp, b, x), 0);
  const Eigen::VectorXd exact = m.dense.llt().solve(rhs);
  const PetscScalar* xa;
  VecGetArrayRead(x, &xa);
  EXPECT_LT((Eigen::Map<const Eigen::VectorXd>(xa, 3 * m.n) - exact).norm(), 1e-12 * exact.norm());
  VecRestoreArrayRead(x, &xa);
  // Two columns through PCMatApply: each equals the single solve.
  Mat B, X;
  MatCreateSeqDense(PETSC_COMM_SELF, 3 * m.n, 2, nullptr, &B);
  MatDuplicate(B, MAT_DO_NOT_COPY_VALUES, &X);
  for (int c = 0; c < 2; ++c)
    for (int i = 0; i < 3 * m.n; ++i) MatSetValue(B, i, c, c == 0 ? rhs[i] : 2 * rhs[i] - 1, INSERT_VALUES);
  MatAssemblyBegin(B, MAT_FINAL_ASSEMBLY);
  MatAssemblyEnd(B, MAT_FINAL_ASSEMBLY);
  ASSERT_EQ(PCMatApply(pc, B, X), 0);
  const PetscScalar* xs;
  MatDenseGetArrayRead(X, &xs);
  const Eigen::VectorXd second = m.dense.llt().solve(2 * rhs - Eigen::VectorXd::Ones(3 * m.n));
  EXPECT_LT((Eigen::Map<const Eigen::VectorXd>(xs, 3 * m.n) - exact).norm(), 1e-12 * exact.norm());
  EXPECT_LT((Eigen::Map<const Eigen::VectorXd>(xs + 3 * m.n, 3 * m.n) - second).norm(), 1e-12 * second.norm());
  MatDenseRestoreArrayRead(X, &xs);
  // Another pattern: after forget_pattern the next set-up analyses it.
  const BlockMatrix other = random_matrix(50, 140, 6);
  Mat A2 = sbaij(other);
  f.forget_pattern();
  KSPSetOperators(ksp, A2, A2);
  ASSERT_EQ(KSPSolve(ksp, b, x), 0);
  const Eigen::VectorXd exact2 = other.dense.llt().solve(rhs);
  VecGetArrayRead(x, &xa);
  EXPECT_LT((Eigen::Map<const Eigen::VectorXd>(xa, 3 * m.n) - exact2).norm(), 1e-12 * exact2.norm());
  VecRestoreArrayRead(x, &xa);
  // Not positive definite: KSP stops with DIVERGED_PC_FAILED, not with a wrong answer.
  MatShift(A2, -1e3);
  KSPSetOperators(ksp, A2, A2);
  KSPSolve(ksp, b, x);
  KSPConvergedReason reason;
  KSPGetConvergedReason(ksp, &reason);
  EXPECT_EQ(reason, KSP_DIVERGED_PC_FAILED);
  for (Mat* mat : {&A, &A2, &B, &X}) MatDestroy(mat);
  VecDestroy(&b);
  VecDestroy(&x);
  KSPDestroy(&ksp);
}

// One rank factorises with it unless the options name a package, a preconditioner or a
// matrix type it cannot read.
TEST(BlockCholesky, IsTheResistanceSolversFactorisationOnOneRank) {
  auto description = [] {
    PetscResistanceSolver solver(PETSC_COMM_SELF, 0);
    return solver.description();
  };
  EXPECT_EQ(description(), std::string("cg + ") + kBlockCholeskyName + ", adaptive lag");
  PetscOptionsSetValue(nullptr, "-pc_factor_mat_solver_type", "petsc");
  EXPECT_EQ(description(), "cg + cholesky (petsc, nested-dissection order), adaptive lag");
  PetscOptionsClearValue(nullptr, "-pc_factor_mat_solver_type");
  PetscOptionsSetValue(nullptr, "-mat_type", "aij");  // the block Cholesky reads SBAIJ only
  EXPECT_EQ(description(), "cg + cholesky (petsc, nested-dissection order), adaptive lag");
  PetscOptionsSetValue(nullptr, "-mat_type", "sbaij");
  EXPECT_EQ(description(), std::string("cg + ") + kBlockCholeskyName + ", adaptive lag");
  PetscOptionsClearValue(nullptr, "-mat_type");
  PetscOptionsSetValue(nullptr, "-pc_type", "icc");
  EXPECT_EQ(description(), "cg + icc, adaptive lag");
  PetscOptionsClearValue(nullptr, "-pc_type");
}

namespace {

// m × m particles on a periodic lattice, each lubricated with its right and upper neighbours
// and the upper-right diagonal, gaps varying with `drift` (so that a second assembly differs
// from the factored one as a later time step does).
void assemble_lattice(ResistanceSolver& solver, int m, double drift) {
  const int n = m * m;
  std::vector<PairIndex> pattern;
  for (int p = 0; p < n; ++p) {
    const int x = p % m, y = p / m;
    for (const auto& [dx, dy] : {std::pair{1, 0}, {0, 1}, {1, 1}}) {
      const int q = (x + dx) % m + m * ((y + dy) % m);
      pattern.emplace_back(std::min(p, q), std::max(p, q));
    }
  }
  solver.begin_assembly(n, {}, pattern, false);
  for (int k = 0; k < n; ++k) solver.add_self(k, drag_translation(1.0), drag_rotation(1.0));
  for (std::size_t p = 0; p < pattern.size(); ++p) {
    const auto [i, j] = pattern[p];
    const double h = 0.01 * (1.0 + 0.8 * std::sin(0.7 * i + 0.3 * j + drift));
    const Vec2 nrm(std::cos(0.4 * i + 0.1 * j), std::sin(0.4 * i + 0.1 * j));
    solver.add_pair(static_cast<int>(p), i, j, lubrication_pair(1.0, 1.0, nrm, h, LubricationParams{}).R_FU);
  }
  solver.end_assembly();
}

}  // namespace

TEST(BlockCholesky, TwoLaggedSolvesInLockstepAreThoseOfTwoSeparateSolves) {
  const int m = 12, n = m * m;
  // Refactorise every 1000 assemblies: the second assembly below reuses the first's factor.
  PetscResistanceSolver lockstep(PETSC_COMM_SELF, 1000), separate(PETSC_COMM_SELF, 1000);
  std::vector<double> b1(3 * n), b2(3 * n);
  for (int k = 0; k < 3 * n; ++k) b1[k] = std::cos(0.3 * k), b2[k] = std::sin(0.7 * k) + 0.2;
  std::vector<double> x1, x2, y1, y2;
  for (ResistanceSolver* s : {static_cast<ResistanceSolver*>(&lockstep), static_cast<ResistanceSolver*>(&separate)})
    assemble_lattice(*s, m, 0.0);
  lockstep.solve_two(b1, x1, "first", b2, x2, "second");  // fresh factors: one pass
  separate.solve_two(b1, y1, "first", b2, y2, "second");
  for (ResistanceSolver* s : {static_cast<ResistanceSolver*>(&lockstep), static_cast<ResistanceSolver*>(&separate)})
    assemble_lattice(*s, m, 0.05);
  for (int k = 0; k < 3 * n; ++k) b1[k] += 3 * std::cos(1.1 * k);  // the first starts further off
  const thicken_test::LockstepComparison c = thicken_test::compare_lockstep(lockstep, separate, b1, b2, x1, x2);
  EXPECT_GE(std::min(c.lockstep[0].iterations, c.lockstep[1].iterations), 2);  // both iterate with the lagged factor
  EXPECT_NE(c.lockstep[0].iterations, c.lockstep[1].iterations);  // and one finishes first
  EXPECT_LT(c.difference[0], 1e-12);
  EXPECT_LT(c.difference[1], 1e-12);
  // Both meet the tolerance on the true residual.
  std::vector<double> r;
  for (const auto& [x, b] : {std::pair{&x1, &b1}, {&x2, &b2}}) {
    lockstep.multiply(*x, r);
    double rr = 0, bb = 0;
    for (int k = 0; k < 3 * n; ++k) rr += (r[k] - (*b)[k]) * (r[k] - (*b)[k]), bb += (*b)[k] * (*b)[k];
    EXPECT_LT(std::sqrt(rr / bb), 2e-7);
  }
}

// The adaptive lag prices a factorisation by its work per block of L, from a floor (14, or 20
// with single-precision passes) up: 0.28 or 0.4 times that work.
TEST(BlockCholesky, TheLagPricesALargerFactorisationHigher) {
  auto factorised = [](PetscResistanceSolver& solver, int m) {  // an m × m lattice, one solve
    assemble_lattice(solver, m, 0.0);
    std::vector<double> b(3 * m * m, 1.0), x;
    solver.solve(b, x, "only");
  };
  PetscResistanceSolver small(PETSC_COMM_SELF, 0), large(PETSC_COMM_SELF, 0);
  factorised(small, 12);
  factorised(large, 100);  // 10⁴ particles: a factor above -pc_thicken_single_precision_blocks
  EXPECT_FALSE(small.single_precision_passes());
  EXPECT_TRUE(large.single_precision_passes());
  const double w_small = small.factor_work_per_block(), w = large.factor_work_per_block();
  std::printf("[measured] work per block of L: %.2f (144 particles), %.2f (10⁴)\n", w_small, w);
  EXPECT_GT(w_small, 2.0);
  EXPECT_LT(w_small, 14 / 0.28) << "the floor applies";
  EXPECT_EQ(small.factor_cost(), 14);
  EXPECT_GT(w, 3 * w_small) << "the work per block grows with the factor";
  EXPECT_GT(0.4 * w, 20) << "above the floor";
  EXPECT_DOUBLE_EQ(large.factor_cost(), 0.4 * w);
  PetscOptionsSetValue(nullptr, "-pc_thicken_single_precision_blocks", "-1");
  PetscResistanceSolver in_double(PETSC_COMM_SELF, 0);
  PetscOptionsClearValue(nullptr, "-pc_thicken_single_precision_blocks");
  factorised(in_double, 100);
  EXPECT_FALSE(in_double.single_precision_passes());
  EXPECT_DOUBLE_EQ(in_double.factor_work_per_block(), w);
  EXPECT_DOUBLE_EQ(in_double.factor_cost(), std::max(14.0, 0.28 * w));
  PetscResistanceSolver given(PETSC_COMM_SELF, 0, 9);  // -thicken_pc_lag_factor_cost 9
  factorised(given, 100);
  EXPECT_EQ(given.factor_cost(), 9);
}

// The factor's storage (huge_pages.hpp): plain memory below 2 MiB, aligned to 2 MiB from there
// on (huge pages where the kernel grants them), and otherwise an ordinary vector through
// growth, copies and frees (the ASan build of scripts/leakcheck checks the frees).
TEST(HugePageVector, AlignsLargeArraysAndBehavesAsAVector) {
  constexpr std::size_t kPage = HugePageAllocator<double>::kPage;
  auto aligned = [&](const HugePageVector<double>& v) {
    return reinterpret_cast<std::uintptr_t>(v.data()) % kPage == 0;
  };
  HugePageVector<double> small(100, 1.0);
  HugePageVector<double> large(3 * kPage / sizeof(double), 2.0);
  EXPECT_TRUE(aligned(large));
  large.resize(5 * kPage / sizeof(double) + 7, 3.0);  // reallocates, keeping the values
  EXPECT_TRUE(aligned(large));
  EXPECT_EQ(large.front(), 2.0);
  EXPECT_EQ(large[3 * kPage / sizeof(double) - 1], 2.0);
  EXPECT_EQ(large.back(), 3.0);
  const HugePageVector<double> copy = large;
  EXPECT_TRUE(aligned(copy));
  EXPECT_TRUE(copy == large);
  small.assign(large.end() - 10, large.end());
  EXPECT_EQ(small.size(), 10u);
  EXPECT_EQ(small[9], 3.0);
  large.clear();
  large.shrink_to_fit();
  EXPECT_EQ(large.capacity(), 0u);
}

// The fill-reducing order (ordering.cpp): a permutation; a pair given twice or in both
// orientations is one edge of the graph, so the order is that of the clean pattern; and on a
// lattice it separates: the factor has far fewer blocks than in the lattice's own order.
namespace {

// The bonds of a side × side square lattice (not periodic).
std::vector<PairIndex> lattice_bonds(int side) {
  std::vector<PairIndex> bonds;
  for (int y = 0; y < side; ++y)
    for (int x = 0; x + 1 < side; ++x) {
      bonds.emplace_back(x + side * y, x + 1 + side * y);
      bonds.emplace_back(y + side * x, y + side * (x + 1));
    }
  return bonds;
}

volatile std::sig_atomic_t sigterms = 0;
void count_sigterm(int) { sigterms = sigterms + 1; }

}  // namespace

TEST(NestedDissection, IsAPermutationOfTheGraphWithoutRepeatsThatReducesFill) {
  const int side = 30, n = side * side;
  const std::vector<PairIndex> bonds = lattice_bonds(side);
  const std::vector<int> order = nested_dissection(n, bonds);
  std::vector<int> sorted = order;
  std::sort(sorted.begin(), sorted.end());
  for (int k = 0; k < n; ++k) ASSERT_EQ(sorted[k], k);
  std::vector<PairIndex> repeated = bonds;
  for (std::size_t k = 0; k < bonds.size(); k += 3) repeated.emplace_back(bonds[k].second, bonds[k].first);
  for (std::size_t k = 1; k < bonds.size(); k += 5) repeated.push_back(bonds[k]);
  EXPECT_EQ(nested_dissection(n, repeated), order);
  // Blocks of L from the elimination: the lattice order fills the band (side per row), the
  // dissection about n log n.
  auto factor_blocks = [&](const std::vector<int>& at) {
    std::vector<PetscInt> ia(1, 0), ja;
    std::vector<std::vector<int>> upper(n);
    for (int k = 0; k < n; ++k) upper[k].push_back(k);
    for (const auto& [i, j] : bonds) upper[std::min(at[i], at[j])].push_back(std::max(at[i], at[j]));
    for (auto& row : upper) {
      std::sort(row.begin(), row.end());
      ja.insert(ja.end(), row.begin(), row.end());
      ia.push_back(static_cast<PetscInt>(ja.size()));
    }
    BlockCholesky c;
    c.analyse(n, ia.data(), ja.data());
    return c.factor_blocks();
  };
  std::vector<int> natural(n);
  for (int k = 0; k < n; ++k) natural[k] = k;
  const long banded = factor_blocks(natural), dissected = factor_blocks(order);
  std::printf("[measured] %d² lattice: %ld blocks of L in lattice order, %ld in nested dissection\n", side, banded,
              dissected);
  EXPECT_LT(dissected, 0.6 * banded);
}

// SIGTERM (SLURM's, before a time limit) sent again and again during an ordering: METIS (its
// GKlib) would catch one and fail the ordering, so a run stopped with exit 3 instead of a
// checkpoint; and it left the handler one-shot, so that a second SIGTERM killed the process
// (this test then died in about 1 run of 7). Now the ordering completes, gives the same order,
// and the signals reach the process's own handler afterwards, as often as they come
// (held_signals.hpp).
TEST(NestedDissection, ASigtermDuringTheOrderingWaitsForItsEnd) {
  const int side = 200, n = side * side;
  const std::vector<PairIndex> bonds = lattice_bonds(side);
  const std::vector<int> quiet = nested_dissection(n, bonds);
  struct sigaction count = {}, previous;
  count.sa_handler = count_sigterm;
  sigemptyset(&count.sa_mask);
  sigaction(SIGTERM, &count, &previous);
  sigterms = 0;
  std::atomic<bool> started{false}, done{false};
  const pthread_t orderer = pthread_self();
  std::thread sender([&] {
    while (!done) {
      pthread_kill(orderer, SIGTERM);
      started = true;
      std::this_thread::sleep_for(std::chrono::microseconds(500));
    }
  });
  while (!started) std::this_thread::yield();  // the first signal is out (a loaded machine may delay the thread)
  std::vector<int> order;
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_NO_THROW(order = nested_dissection(n, bonds));
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  done = true;
  sender.join();
  // METIS left the handler as it was, not one-shot (GKlib reinstalls it with sysv_signal): a
  // later SIGTERM reaches it too.
  struct sigaction after;
  sigaction(SIGTERM, nullptr, &after);
  sigaction(SIGTERM, &previous, nullptr);
  EXPECT_TRUE(after.sa_handler == count_sigterm);
  EXPECT_EQ(after.sa_flags & (SA_RESETHAND | SA_NODEFER), 0) << std::hex << after.sa_flags;
  std::printf("[measured] ordering of %d vertices under SIGTERM every 0.5 ms: %.3f s, %d signals handled\n", n,
              seconds, static_cast<int>(sigterms));
  EXPECT_EQ(order, quiet);
  EXPECT_GE(sigterms, 1);
}
