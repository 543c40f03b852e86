// The subdomain Cholesky (solver/subdomain_cholesky.cpp), under mpiexec -n 1, 2 and 4: each
// rank's interior by the block Cholesky, the separator (particles coupled to a lower rank) by
// the separator tree's dense fronts. It solves an SPD lattice to round-off and gives one rank's
// solution to round-off on any rank count (with the interiors by blocks or in supernodes), its
// separator is the rows next to the lower ranks and the tree's fronts are those of a chain of
// subdomains, several columns (also two interleaved, or one of two, from the single-precision
// copies too) equal single solves, a new pattern is analysed after forget_pattern, a matrix
// that is not positive definite names the rank or the failing front (the same text on every
// rank) and makes KSP stop with DIVERGED_PC_FAILED, and the resistance solver uses it across
// ranks, switching to MUMPS for a largest front above its limit; negative limits
// (-pc_thicken_max_separator, -pc_thicken_supernode_rows) are refused.
#include "solver/mumps_cholesky.hpp"
#include "thicken/options.hpp"
#include "thicken/petsc_solver.hpp"
#include "solver/subdomain_cholesky.hpp"
#include "solver/thicken_pc.hpp"
#include "systems.hpp"
#include "mpi_world.hpp"
#include <gtest/gtest.h>
#include <cmath>
#include <string>
#include <vector>

using namespace thicken;
using thicken_test::assemble_chain;
using thicken_test::chain_residual;
using thicken_test::expect_solver_refuses;
using thicken_test::fill;
using thicken_test::lattice;
using thicken_test::relative_residual;
using thicken_test::world_rank;
using thicken_test::world_size;

namespace {

// x = A⁻¹ b for the columns of b (this rank's unknowns), through f's plain-array solve.
std::vector<std::vector<double>> solve_columns(SubdomainCholesky& f, const std::vector<std::vector<double>>& b) {
  std::vector<std::vector<double>> x(b.size(), std::vector<double>(b[0].size()));
  std::vector<const double*> in;
  std::vector<double*> out;
  for (std::size_t c = 0; c < b.size(); ++c) in.push_back(b[c].data()), out.push_back(x[c].data());
  f.solve(in.data(), out.data(), static_cast<int>(b.size()));
  return x;
}

std::vector<double> values(Vec v) {
  PetscInt n;
  VecGetLocalSize(v, &n);
  const PetscScalar* a;
  VecGetArrayRead(v, &a);
  std::vector<double> out(a, a + n);
  VecRestoreArrayRead(v, &a);
  return out;
}

void set_values(Vec v, const std::vector<double>& in) {
  PetscScalar* a;
  VecGetArray(v, &a);
  std::copy(in.begin(), in.end(), a);
  VecRestoreArray(v, &a);
}

// Solves A x = b (b filled with `phase`) with f; |b − A x| / |b|.
double solve_residual(SubdomainCholesky& f, Mat A, double phase, Vec* solution = nullptr) {
  Vec b, x;
  MatCreateVecs(A, &x, &b);
  fill(b, phase);
  set_values(x, solve_columns(f, {values(b)})[0]);
  const double r = relative_residual(A, b, x);
  if (solution) *solution = x;
  else VecDestroy(&x);
  VecDestroy(&b);
  return r;
}

}  // namespace

TEST(SubdomainCholesky, SolvesToRoundOffAndGivesTheOneRankSolution) {
  for (const bool supernodes : {false, true}) {  // each interior by blocks, or in supernodes (from chains of 4)
    SCOPED_TRACE(supernodes ? "supernodes" : "by blocks");
    const int m = 20;  // 400 particles: whole lattice rows on each of 1, 2 or 4 ranks
    Mat A = lattice(m, true);
    SubdomainCholesky f(PETSC_COMM_WORLD);
    if (supernodes) f.set_supernodes(4, 4);
    ASSERT_EQ(f.factor(A), "");
    if (supernodes) EXPECT_GE(f.supernodes(), 1);
    else EXPECT_EQ(f.supernodes(), 0);
    // The separator is the first lattice row of every rank but the first (coupled to the rank
    // below by the vertical and diagonal bonds); the rest is interior.
    EXPECT_EQ(f.separator_unknowns(), 3 * m * (world_size() - 1));
    EXPECT_EQ(f.interior_blocks(), m * m / world_size() - (world_rank() > 0 ? m : 0));
    // The separator tree of the chain of 1, 2 or 4 row bands: on 2 ranks one front, the one
    // row between them; on 4 the fronts of ranks 0–1 and 2–3 eliminate the rows of ranks 1 and 3
    // (2 rows each, the row of rank 2 left over), the root that of rank 2. Flops on the
    // costliest path: p³/3 + p²r + pr², p = r = 3m below the root, p = 3m at the root.
    const SeparatorTree& tree = f.separator_tree();
    const double row = 3.0 * m, cube = row * row * row;
    const int P = world_size();
    EXPECT_EQ(tree.depth(), P == 1 ? 0 : P == 2 ? 1 : 2);
    EXPECT_EQ(tree.largest_front(), P == 1 ? 0 : P == 2 ? 3 * m : 6 * m);
    EXPECT_DOUBLE_EQ(tree.critical_path_flops(), P == 1 ? 0.0 : P == 2 ? cube / 3 : cube * (7.0 / 3 + 1.0 / 3));
    EXPECT_DOUBLE_EQ(tree.total_flops(), P == 1 ? 0.0 : P == 2 ? cube / 3 : cube * (14.0 / 3 + 1.0 / 3));
    // The work per block of L that prices a factorisation: the largest rank's, on every rank.
    double work[2] = {-f.factor_work_per_block(), f.factor_work_per_block()};
    MPI_Allreduce(MPI_IN_PLACE, work, 2, MPI_DOUBLE, MPI_MAX, PETSC_COMM_WORLD);
    EXPECT_EQ(-work[0], work[1]);
    EXPECT_GT(work[1], 2.0);
    Vec x;
    EXPECT_LT(solve_residual(f, A, 0.3, &x), 1e-12);

    // The same system on this rank alone: the solutions agree to round-off (10⁻¹² relative).
    Mat whole = lattice(m, true, 1.0, PETSC_COMM_SELF);
    SubdomainCholesky one(PETSC_COMM_SELF);
    ASSERT_EQ(one.factor(whole), "");
    EXPECT_EQ(one.separator_unknowns(), 0);
    Vec x1;
    EXPECT_LT(solve_residual(one, whole, 0.3, &x1), 1e-12);
    VecScatter to_all;
    Vec gathered;
    VecScatterCreateToAll(x, &to_all, &gathered);
    VecScatterBegin(to_all, x, gathered, INSERT_VALUES, SCATTER_FORWARD);
    VecScatterEnd(to_all, x, gathered, INSERT_VALUES, SCATTER_FORWARD);
    VecAXPY(gathered, -1.0, x1);
    PetscReal difference, scale;
    VecNorm(gathered, NORM_2, &difference);
    VecNorm(x1, NORM_2, &scale);
    EXPECT_LT(difference, 1e-12 * scale);
    VecScatterDestroy(&to_all);
    VecDestroy(&gathered);
    VecDestroy(&x);
    VecDestroy(&x1);
    MatDestroy(&whole);
    MatDestroy(&A);
  }
}

TEST(SubdomainCholesky, SeveralColumnsInOnePassEqualSingleSolves) {
  Mat A = lattice(12, true);
  SubdomainCholesky f(PETSC_COMM_WORLD);
  ASSERT_EQ(f.factor(A), "");
  Vec b;
  MatCreateVecs(A, nullptr, &b);
  std::vector<std::vector<double>> columns;
  for (int c = 0; c < 4; ++c) {
    fill(b, 1.0 + c);
    columns.push_back(values(b));
  }
  for (int count : {2, 3, 4}) {
    const std::vector<std::vector<double>> some(columns.begin(), columns.begin() + count);
    const auto together = solve_columns(f, some);
    for (int c = 0; c < count; ++c) {
      const auto alone = solve_columns(f, {columns[c]})[0];
      double difference = 0, scale = 0;
      for (std::size_t u = 0; u < alone.size(); ++u) {
        difference += (together[c][u] - alone[u]) * (together[c][u] - alone[u]);
        scale += alone[u] * alone[u];
      }
      MPI_Allreduce(MPI_IN_PLACE, &difference, 1, MPI_DOUBLE, MPI_SUM, PETSC_COMM_WORLD);
      MPI_Allreduce(MPI_IN_PLACE, &scale, 1, MPI_DOUBLE, MPI_SUM, PETSC_COMM_WORLD);
      EXPECT_LT(std::sqrt(difference), 1e-14 * std::sqrt(scale)) << count << " columns, column " << c;
    }
  }
  // Two columns interleaved (unknown u of column c at [2u + c]), as the lockstep CG keeps them.
  const std::size_t unknowns = columns[0].size();
  std::vector<double> pair(2 * unknowns), solved(2 * unknowns);
  for (std::size_t u = 0; u < unknowns; ++u) pair[2 * u] = columns[0][u], pair[2 * u + 1] = columns[1][u];
  f.solve_interleaved(pair.data(), solved.data());
  for (int c = 0; c < 2; ++c) {
    const auto alone = solve_columns(f, {columns[c]})[0];
    double difference = 0, scale = 0;
    for (std::size_t u = 0; u < unknowns; ++u) {
      difference += (solved[2 * u + c] - alone[u]) * (solved[2 * u + c] - alone[u]);
      scale += alone[u] * alone[u];
    }
    MPI_Allreduce(MPI_IN_PLACE, &difference, 1, MPI_DOUBLE, MPI_SUM, PETSC_COMM_WORLD);
    MPI_Allreduce(MPI_IN_PLACE, &scale, 1, MPI_DOUBLE, MPI_SUM, PETSC_COMM_WORLD);
    EXPECT_LT(std::sqrt(difference), 1e-14 * std::sqrt(scale)) << "interleaved, column " << c;
  }
  // One column of the two alone, the other left as it was (a sentinel): in double the single
  // solve's result; from the single-precision copy within its round-off, but not the same.
  SubdomainCholesky copied(PETSC_COMM_WORLD);
  copied.set_single_precision_from(0);
  ASSERT_EQ(copied.factor(A), "");
  ASSERT_TRUE(copied.has_single_precision());
  // Every front of the separator tree keeps its copy too (rank 0 leads the root's), the
  // double-only factor none.
  EXPECT_EQ(copied.separator_tree().single_precision_fronts(), copied.separator_tree().fronts());
  if (world_size() > 1 && world_rank() == 0) EXPECT_GE(copied.separator_tree().fronts(), 1);
  EXPECT_EQ(f.separator_tree().single_precision_fronts(), 0);
  for (int c = 0; c < 2; ++c) {
    const auto alone = solve_columns(f, {columns[c]})[0];
    double d[3] = {0, 0, 0};  // |x − alone|² in double, in single; |alone|²
    for (const bool single : {false, true}) {
      const double sentinel = -7.5;
      std::vector<double> one(2 * unknowns, sentinel);
      const auto p = single ? BlockCholesky::Precision::single : BlockCholesky::Precision::full;
      (single ? copied : f).solve_one_of_two(pair.data(), one.data(), c, p);
      for (std::size_t u = 0; u < unknowns; ++u) {
        ASSERT_EQ(one[2 * u + 1 - c], sentinel) << "the other column was written";
        d[single] += (one[2 * u + c] - alone[u]) * (one[2 * u + c] - alone[u]);
      }
    }
    for (std::size_t u = 0; u < unknowns; ++u) d[2] += alone[u] * alone[u];
    MPI_Allreduce(MPI_IN_PLACE, d, 3, MPI_DOUBLE, MPI_SUM, PETSC_COMM_WORLD);
    EXPECT_LT(std::sqrt(d[0]), 1e-14 * std::sqrt(d[2])) << "one of two, column " << c;
    EXPECT_GT(std::sqrt(d[1]), 1e-12 * std::sqrt(d[2])) << "one of two in single precision, column " << c;
    EXPECT_LT(std::sqrt(d[1]), 1e-5 * std::sqrt(d[2])) << "one of two in single precision, column " << c;
  }
  VecDestroy(&b);
  MatDestroy(&A);
}

TEST(SubdomainCholesky, ANewPatternIsAnalysedAfterForgetPattern) {
  SubdomainCholesky f(PETSC_COMM_WORLD);
  Mat A = lattice(10, false);
  ASSERT_EQ(f.factor(A), "");
  Mat scaled = lattice(10, false, 3.0);  // same pattern, new values: the analysis serves
  ASSERT_EQ(f.factor(scaled), "");
  EXPECT_LT(solve_residual(f, scaled, 2.0), 1e-12);
  Mat denser = lattice(10, true);
  if (world_size() > 1) {  // the new blocks across ranks are noticed
    EXPECT_THROW(f.factor(denser), SolveError);
  }
  f.forget_pattern();
  ASSERT_EQ(f.factor(denser), "");
  EXPECT_LT(solve_residual(f, denser, 2.0), 1e-12);
  EXPECT_GT(solve_residual(f, denser, 2.0), 0.0);
  MatDestroy(&A);
  MatDestroy(&scaled);
  MatDestroy(&denser);
}

TEST(SubdomainCholesky, AMatrixThatIsNotPositiveDefiniteSaysWhere) {
  const int m = 12, P = world_size();
  // A negative drag on the last particle, inside the last rank's interior.
  Mat A = lattice(m, false, 1.0, PETSC_COMM_WORLD, m * m - 1, -1000.0);
  SubdomainCholesky f(PETSC_COMM_WORLD);
  const std::string interior = f.factor(A);
  EXPECT_NE(interior.find("on rank " + std::to_string(P - 1) + " (interior)"), std::string::npos) << interior;
  EXPECT_NE(interior.find("not positive definite"), std::string::npos) << interior;
  EXPECT_EQ(f.failure(), interior);
  // The same text on every rank.
  int length = static_cast<int>(interior.size()), shortest = length, longest = length;
  MPI_Allreduce(&length, &shortest, 1, MPI_INT, MPI_MIN, PETSC_COMM_WORLD);
  MPI_Allreduce(&length, &longest, 1, MPI_INT, MPI_MAX, PETSC_COMM_WORLD);
  EXPECT_EQ(shortest, longest);

  // Through the thicken PC, KSP stops with DIVERGED_PC_FAILED.
  KSP ksp;
  KSPCreate(PETSC_COMM_WORLD, &ksp);
  KSPSetType(ksp, KSPPREONLY);
  PC pc;
  KSPGetPC(ksp, &pc);
  register_thicken_pc();  // the registered PC type "thicken" with its subdomain kernel
  PCSetType(pc, kThickenPC);
  ThickenPC& g = *thicken_pc(pc);
  g.use(ThickenPC::Kernel::subdomain);
  KSPSetOperators(ksp, A, A);
  Vec b, x;
  MatCreateVecs(A, &x, &b);
  fill(b, 0.0);
  KSPSolve(ksp, b, x);
  KSPConvergedReason reason;
  KSPGetConvergedReason(ksp, &reason);
  EXPECT_EQ(reason, KSP_DIVERGED_PC_FAILED);
  EXPECT_EQ(g.failure(), interior);

  if (P > 1) {
    // On the first particle of rank 1, which is in the separator: its Schur complement fails.
    Mat B = lattice(m, false, 1.0, PETSC_COMM_WORLD, m * m / P, -1000.0);
    const std::string separator = f.factor(B);
    // (the front of ranks 0 and 1, at the root for two ranks and below it for four)
    EXPECT_NE(separator.find("separator's front of ranks 0–1"), std::string::npos) << separator;
    EXPECT_NE(separator.find("not positive definite"), std::string::npos) << separator;
    MatDestroy(&B);
  }
  if (P == 4) {
    // On the first particle of rank 3: the front of ranks 2–3 fails, and is the one named, not
    // the root above it (which is then not factorised).
    Mat C = lattice(m, false, 1.0, PETSC_COMM_WORLD, 3 * m * m / P, -1000.0);
    const std::string below = f.factor(C);
    EXPECT_NE(below.find("separator's front of ranks 2–3"), std::string::npos) << below;
    MatDestroy(&C);
  }
  // A good matrix through the PC solves.
  Mat good = lattice(m, false);
  g.forget_pattern();
  KSPSetOperators(ksp, good, good);
  KSPSolve(ksp, b, x);
  KSPGetConvergedReason(ksp, &reason);
  EXPECT_GT(reason, 0);
  EXPECT_LT(relative_residual(good, b, x), 1e-12);
  VecDestroy(&b);
  VecDestroy(&x);
  KSPDestroy(&ksp);
  MatDestroy(&good);
  MatDestroy(&A);
}

// Across ranks the resistance solver factorises by subdomains unless the separator exceeds
// -pc_thicken_max_separator (then MUMPS: test_mumps_cholesky); a negative limit is refused,
// and so is a negative -pc_thicken_supernode_rows.
TEST(SubdomainCholesky, TheResistanceSolverUsesItAcrossRanks) {
  if (world_size() > 1) {
    PetscResistanceSolver solver(PETSC_COMM_WORLD, 0);
    EXPECT_EQ(solver.description(), std::string("cg + ") + kSubdomainCholeskyName + ", adaptive lag");
  }
  if (world_size() > 1)
    expect_solver_refuses("-pc_thicken_max_separator", "-1",
                          "-pc_thicken_max_separator: -1 is outside the allowed range [0, inf)");
  // The block Cholesky's -pc_thicken_supernode_rows, on one rank and across ranks.
  expect_solver_refuses("-pc_thicken_supernode_rows", "-1",
                        "-pc_thicken_supernode_rows: -1 is outside the allowed range [0, inf)");
}

// The choice is made again at every new pattern: with the limit at 3 unknowns per rank
// boundary, one cross pair per boundary is factorised by subdomains, two by MUMPS, and one
// again by subdomains; each solves to round-off.
TEST(SubdomainCholesky, TheSolverSwitchesToMumpsForALargeSeparatorAndBack) {
  if (world_size() == 1 || !mumps_cholesky_available()) GTEST_SKIP() << "needs several ranks and MUMPS";
  const std::string limit = std::to_string(3 * (world_size() - 1));
  PetscOptionsSetValue(nullptr, "-pc_thicken_max_separator", limit.c_str());
  PetscResistanceSolver solver(PETSC_COMM_WORLD, 0);
  PetscOptionsClearValue(nullptr, "-pc_thicken_max_separator");
  for (int cross : {1, 2, 1}) {
    assemble_chain(solver, 1.0, cross);
    std::vector<double> b(12), x;
    for (int k = 0; k < 12; ++k) b[k] = std::cos(0.5 * k + world_rank());
    solver.solve(b, x, "chain");
    EXPECT_EQ(solver.description(), std::string("cg + ") + (cross == 1 ? kSubdomainCholeskyName : kMumpsCholeskyName) +
                                        ", adaptive lag")
        << cross << " cross pairs";
    EXPECT_LT(chain_residual(solver, b, x), 1e-10) << cross << " cross pairs";
  }
}
