// MUMPS called directly in thicken's nested-dissection order (solver/mumps_cholesky.cpp), under
// mpiexec -n 1, 2 and 4: the factor solves an SPD block matrix to round-off in the ordering we
// pass, two columns in one pass equal two solves, a changed pattern is analysed afresh, an
// indefinite matrix fails with its reason, PETSc's -mat_mumps_* options apply (those the
// interface fixes are refused), and the resistance solver uses it by default across ranks and
// reports its failures.
#include "thicken/options.hpp"
#include "solver/ordering.hpp"
#include "solver/block_cholesky.hpp"
#include "solver/mumps_cholesky.hpp"
#include "solver/thicken_pc.hpp"
#include "thicken/petsc_solver.hpp"
#include "systems.hpp"
#include "mpi_world.hpp"
#include <gtest/gtest.h>
#include <algorithm>
#include <array>
#include <cmath>
#include <string>

using namespace thicken;

using thicken_test::assemble_chain;
using thicken_test::chain_residual;
using thicken_test::fill;
using thicken_test::lattice;
using thicken_test::relative_residual;
using thicken_test::world_rank;
using thicken_test::world_size;

namespace {

// Solves A x = b (b filled with `phase`) with f's factor; |b − A x| / |b|.
double solve_residual(MumpsCholesky& f, Mat A, double phase) {
  Vec b, x;
  MatCreateVecs(A, &x, &b);
  fill(b, phase);
  f.solve(b, x);
  const double r = relative_residual(A, b, x);
  VecDestroy(&b);
  VecDestroy(&x);
  return r;
}

}  // namespace

TEST(MumpsCholesky, SolvesToRoundOffInTheOrderingPassed) {
  if (!mumps_cholesky_available()) GTEST_SKIP() << "built without MUMPS's C interface";
  Mat A = lattice(20, false);
  MumpsCholesky f(PETSC_COMM_WORLD);
  ASSERT_EQ(f.factor(A), "");
  EXPECT_EQ(f.ordering_used(), 1);  // PERM_IN, not one of MUMPS's own
  EXPECT_GT(f.factor_flops(), 0);
  EXPECT_LT(solve_residual(f, A, 0.0), 1e-13);
  MatDestroy(&A);
}

TEST(MumpsCholesky, TwoColumnsInOnePassEqualTwoSolves) {
  if (!mumps_cholesky_available()) GTEST_SKIP() << "built without MUMPS's C interface";
  Mat A = lattice(12, true);
  MumpsCholesky f(PETSC_COMM_WORLD);
  ASSERT_EQ(f.factor(A), "");
  PetscInt local;
  MatGetLocalSize(A, &local, nullptr);
  Mat B, X;
  MatCreateDense(PETSC_COMM_WORLD, local, PETSC_DECIDE, PETSC_DETERMINE, 2, nullptr, &B);
  MatDuplicate(B, MAT_DO_NOT_COPY_VALUES, &X);
  for (PetscInt k = 0; k < 2; ++k) {
    Vec column;
    MatDenseGetColumnVecWrite(B, k, &column);
    fill(column, 1.0 + k);
    MatDenseRestoreColumnVecWrite(B, k, &column);
  }
  f.solve(B, X);
  Vec b, x, single;
  MatCreateVecs(A, &x, &b);
  VecDuplicate(x, &single);
  for (PetscInt k = 0; k < 2; ++k) {
    fill(b, 1.0 + k);
    f.solve(b, single);
    Vec column;
    MatDenseGetColumnVecRead(X, k, &column);
    VecCopy(column, x);
    MatDenseRestoreColumnVecRead(X, k, &column);
    EXPECT_LT(relative_residual(A, b, x), 1e-13) << "column " << k;
    VecAXPY(x, -1.0, single);
    PetscReal difference, scale;
    VecNorm(x, NORM_2, &difference);
    VecNorm(single, NORM_2, &scale);
    EXPECT_LT(difference, 1e-14 * scale) << "column " << k;
  }
  VecDestroy(&b);
  VecDestroy(&x);
  VecDestroy(&single);
  MatDestroy(&B);
  MatDestroy(&X);
  MatDestroy(&A);
}

TEST(MumpsCholesky, AChangedPatternIsAnalysedAfresh) {
  if (!mumps_cholesky_available()) GTEST_SKIP() << "built without MUMPS's C interface";
  MumpsCholesky f(PETSC_COMM_WORLD);
  Mat A = lattice(10, false);
  ASSERT_EQ(f.factor(A), "");
  // Same pattern, new values: the old analysis serves.
  Mat scaled = lattice(10, false, 3.0);
  ASSERT_EQ(f.factor(scaled), "");
  // Diagonal bonds: more entries, which the next factor() must notice without being told.
  Mat denser = lattice(10, true);
  ASSERT_EQ(f.factor(denser), "");
  Vec b, x;
  MatCreateVecs(A, &x, &b);
  fill(b, 2.0);
  f.solve(b, x);
  EXPECT_LT(relative_residual(denser, b, x), 1e-13);
  EXPECT_GT(relative_residual(A, b, x), 1e-3);  // it is not the first matrix's solution
  VecDestroy(&b);
  VecDestroy(&x);
  MatDestroy(&A);
  MatDestroy(&scaled);
  MatDestroy(&denser);
}

TEST(MumpsCholesky, AMatrixThatIsNotPositiveDefiniteFailsWithItsReason) {
  if (!mumps_cholesky_available()) GTEST_SKIP() << "built without MUMPS's C interface";
  Mat A = lattice(8, false, -50.0);  // a negative drag larger than the bonds
  MumpsCholesky f(PETSC_COMM_WORLD);
  const std::string failure = f.factor(A);
  EXPECT_NE(failure.find("not positive definite"), std::string::npos) << failure;
  EXPECT_EQ(f.failure(), failure);
  Vec b, x;
  MatCreateVecs(A, &x, &b);
  fill(b, 0.0);
  f.solve(b, x);  // no factor: Inf, which stops any Krylov solve
  PetscReal norm;
  VecNorm(x, NORM_2, &norm);
  EXPECT_FALSE(std::isfinite(norm));
  VecDestroy(&b);
  VecDestroy(&x);
  MatDestroy(&A);
}

namespace {

// Solves the chain to round-off with the configured solver, then fails on a negative drag.
void check_solver_failure_report(const std::string& which) {
  SCOPED_TRACE(which);
  PetscResistanceSolver solver(PETSC_COMM_WORLD, 0);
  PC pc;
  KSPGetPC(solver.ksp(), &pc);
  PetscBool shell = PETSC_FALSE;  // the thicken PC
  PetscObjectTypeCompare((PetscObject)pc, kThickenPC, &shell);
  EXPECT_EQ(shell == PETSC_TRUE, world_size() == 1 || which == "default" || mumps_cholesky_available());

  assemble_chain(solver, 1.0);
  std::vector<double> b(12), x;
  for (int k = 0; k < 12; ++k) b[k] = std::cos(0.5 * k + world_rank());
  const SolveStats st = solver.solve(b, x, "chain");
  EXPECT_LE(st.iterations, 2);  // a fresh exact factor (a second for round-off at 10⁻¹²)
  EXPECT_LT(chain_residual(solver, b, x), 1e-12);

  if (!shell) return;
  assemble_chain(solver, -100.0);  // a negative drag: not positive definite
  try {
    solver.solve(b, x, "chain");
    ADD_FAILURE() << "the solve of an indefinite matrix did not fail";
  } catch (const SolveError& e) {
    EXPECT_NE(std::string(e.what()).find("not positive definite"), std::string::npos) << e.what();
  }
}

}  // namespace

// The resistance solver's thicken PC diagnoses a failure: thicken's block Cholesky on one rank;
// across ranks the subdomain Cholesky and, with -pc_thicken_max_separator 0, MUMPS.
TEST(MumpsCholesky, TheResistanceSolverUsesItAcrossRanksAndReportsItsFailures) {
  for (const char* limit : {"", "0"}) {
    if (*limit) PetscOptionsSetValue(nullptr, "-pc_thicken_max_separator", limit);
    check_solver_failure_report(*limit ? "MUMPS" : "default");
    PetscOptionsClearValue(nullptr, "-pc_thicken_max_separator");
  }
}

// Across ranks MUMPS in our order is the factorisation for a large separator (on one rank
// thicken's block Cholesky, test_block_cholesky); naming a package keeps PETSc's interface to it.
// description() says which (bench and run print it).
TEST(MumpsCholesky, IsTheFactorisationAcrossRanks) {
  auto pc_type = [] {
    PetscResistanceSolver solver(PETSC_COMM_WORLD, 0);
    PC pc;
    KSPGetPC(solver.ksp(), &pc);
    PCType type;
    PCGetType(pc, &type);
    return std::string(type) + ": " + solver.description();
  };
  if (world_size() == 1) {
    EXPECT_EQ(pc_type(), std::string("thicken: cg + ") + kBlockCholeskyName + ", adaptive lag");
  } else if (mumps_cholesky_available()) {
    // The subdomain Cholesky, unless the separator is larger than -pc_thicken_max_separator
    // (test_subdomain_cholesky); with the limit at zero always MUMPS.
    PetscOptionsSetValue(nullptr, "-pc_thicken_max_separator", "0");
    PetscResistanceSolver solver(PETSC_COMM_WORLD, 0);
    assemble_chain(solver, 1.0);
    EXPECT_EQ(solver.description(), "cg + MUMPS Cholesky in thicken's nested-dissection order, adaptive lag");
    PetscOptionsClearValue(nullptr, "-pc_thicken_max_separator");
  }
  PetscOptionsSetValue(nullptr, "-pc_factor_mat_solver_type", "mumps");
  EXPECT_EQ(pc_type(), "cholesky: cg + cholesky (mumps), adaptive lag");  // PETSc's interface
  PetscOptionsClearValue(nullptr, "-pc_factor_mat_solver_type");
}

// PETSc's -mat_mumps_* options apply to the direct interface too: -mat_mumps_icntl_7 picks one of
// MUMPS's own orderings; those that fix how the interface hands MUMPS its data are refused.
TEST(MumpsCholesky, MumpsOptionsApplyAndThoseItFixesAreRefused) {
  if (!mumps_cholesky_available()) GTEST_SKIP() << "built without MUMPS's C interface";
  Mat A = lattice(10, false);
  PetscOptionsSetValue(nullptr, "-mat_mumps_icntl_7", "2");  // AMF
  PetscOptionsSetValue(nullptr, "-mat_mumps_icntl_14", "40");
  {
    MumpsCholesky f(PETSC_COMM_WORLD);
    ASSERT_EQ(f.factor(A), "");
    EXPECT_EQ(f.ordering_used(), 2);
    EXPECT_LT(solve_residual(f, A, 0.5), 1e-13);
  }
  PetscOptionsClearValue(nullptr, "-mat_mumps_icntl_7");
  PetscOptionsClearValue(nullptr, "-mat_mumps_icntl_14");
  PetscOptionsSetValue(nullptr, "-mat_mumps_icntl_20", "10");
  try {
    MumpsCholesky f(PETSC_COMM_WORLD);
    ADD_FAILURE() << "-mat_mumps_icntl_20 was accepted";
  } catch (const SolverOptionError& e) {
    EXPECT_NE(std::string(e.what()).find("-mat_mumps_icntl_20"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("-pc_factor_mat_solver_type mumps"), std::string::npos) << e.what();
  }
  PetscOptionsClearValue(nullptr, "-mat_mumps_icntl_20");
  MatDestroy(&A);
}

// The order we pass is a permutation of the particles and repeats for the same pattern, so that
// a restart factorises alike. (Whether it beats MUMPS's own is a benchmark, not a test: on the
// disordered pair graphs of a packing it costs 19–22 % fewer flops at N = 10⁴, on a regular
// 60 × 60 lattice with diagonal bonds AMF's costs 20 % fewer; docs/performance.md.)
TEST(MumpsCholesky, OurOrderIsAPermutationAndDeterministic) {
  const int m = 60;
  std::vector<PairIndex> bonds;
  for (int p = 0; p < m * m; ++p) {
    if (p % m + 1 < m) bonds.emplace_back(p, p + 1);
    if (p + m < m * m) bonds.emplace_back(p, p + m);
  }
  const std::vector<int> order = nested_dissection(m * m, bonds);
  std::vector<int> sorted = order;
  std::sort(sorted.begin(), sorted.end());
  for (int p = 0; p < m * m; ++p) ASSERT_EQ(sorted[p], p);
  EXPECT_EQ(nested_dissection(m * m, bonds), order);
  // Nested dissection numbers the top separator last: the last m particles of the m × m
  // square lattice lie on a thin line across its middle (an identity or random order would not).
  std::vector<int> at(m * m);
  for (int p = 0; p < m * m; ++p) at[order[p]] = p;
  bool separator = false;
  for (int across : {0, 1}) {  // the line's direction: 0 along columns (x fixed), 1 along rows
    int lo = m, hi = -1, along_lo = m, along_hi = -1;
    for (int k = m * m - m; k < m * m; ++k) {
      const int c = across == 0 ? at[k] % m : at[k] / m, d = across == 0 ? at[k] / m : at[k] % m;
      lo = std::min(lo, c), hi = std::max(hi, c), along_lo = std::min(along_lo, d), along_hi = std::max(along_hi, d);
    }
    separator = separator || (hi - lo <= m / 4 && lo >= m / 4 && hi <= 3 * m / 4 && along_hi - along_lo >= m / 2);
  }
  EXPECT_TRUE(separator) << "the last-numbered particles are not a separator across the lattice";
}
