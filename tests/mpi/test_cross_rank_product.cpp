// The two-column product with R_FU in one pass (solver/cross_rank_product.cpp across ranks, the
// block Cholesky's SBAIJ storage on one rank), under mpiexec -n 1, 2 and 4: it equals two
// single products (PETSc's MatMult) to round-off, after a new pattern and after a reassembly
// on the same pattern, and a full-storage matrix falls back to MatMult; and the lockstep CG
// that uses it (with the subdomain Cholesky's interleaved solves) takes the iterations of two
// separate KSP solves and gives their solutions; with -pc_thicken_single_precision_blocks 0 its passes
// read the factor's single-precision copy and still meet the tolerance, a fresh factor's solve
// staying in double.
#include "thicken/petsc_solver.hpp"
#include "systems.hpp"
#include "mpi_world.hpp"
#include "../support/lockstep_comparison.hpp"
#include <gtest/gtest.h>
#include <petscsys.h>
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

using namespace thicken;

using thicken_test::assemble_chain;
using thicken_test::expect_solver_refuses;
using thicken_test::world_rank;
using thicken_test::world_size;

namespace {

// The largest |difference| over all ranks between the fused product of two columns and two
// single products, relative to the largest |entry|.
double fused_against_single(PetscResistanceSolver& solver) {
  const int n = 4, rank = world_rank();  // the chain's particles per rank
  std::vector<double> x1(3 * n), x2(3 * n), y1, y2, z1, z2;
  for (int u = 0; u < 3 * n; ++u) {
    const double g = 3 * n * rank + u;  // the global unknown
    x1[u] = std::sin(0.3 * g + 0.1);
    x2[u] = std::cos(1.1 * g) - 0.4;
  }
  const std::vector<double>* x[2] = {&x1, &x2};
  std::vector<double>* y[2] = {&y1, &y2};
  solver.multiply(x, y);
  solver.multiply(x1, z1);
  solver.multiply(x2, z2);
  double diff = 0, size = 0;
  for (int u = 0; u < 3 * n; ++u) {
    diff = std::max({diff, std::abs(y1[u] - z1[u]), std::abs(y2[u] - z2[u])});
    size = std::max({size, std::abs(z1[u]), std::abs(z2[u])});
  }
  MPI_Allreduce(MPI_IN_PLACE, &diff, 1, MPI_DOUBLE, MPI_MAX, PETSC_COMM_WORLD);
  MPI_Allreduce(MPI_IN_PLACE, &size, 1, MPI_DOUBLE, MPI_MAX, PETSC_COMM_WORLD);
  return diff / size;
}

}  // namespace

TEST(CrossRankProduct, TwoColumnsInOnePassEqualTwoProducts) {
  PetscResistanceSolver solver(PETSC_COMM_WORLD, 1);
  for (int cross : {1, 3}) {
    assemble_chain(solver, 1.0, cross);
    EXPECT_TRUE(solver.fuses_products()) << world_size() << " ranks";
    const double fresh = fused_against_single(solver);
    // The same pattern with other values: the copies of the cross-rank blocks start from zero.
    assemble_chain(solver, 2.0, cross, 0.5, false);
    const double again = fused_against_single(solver);
    if (world_rank() == 0)
      std::printf("[measured] %d ranks, %d cross pairs per boundary: fused against single products %.1e, %.1e\n",
                  world_size(), cross, fresh, again);
    EXPECT_LT(fresh, 1e-14);
    EXPECT_LT(again, 1e-14);
  }
}

TEST(CrossRankProduct, FullStorageFallsBackToSingleProducts) {
  PetscOptionsSetValue(nullptr, "-mat_type", "aij");
  {
    PetscResistanceSolver solver(PETSC_COMM_WORLD, 1);
    assemble_chain(solver, 1.0, 2);
    EXPECT_FALSE(solver.fuses_products());
    EXPECT_LT(fused_against_single(solver), 1e-15);
  }
  PetscOptionsClearValue(nullptr, "-mat_type");
}

TEST(CrossRankProduct, TwoLaggedSolvesInLockstepAreThoseOfTwoSeparateSolves) {
  // Refactorise every 1000 assemblies: the second assembly reuses the first's factor.
  PetscResistanceSolver lockstep(PETSC_COMM_WORLD, 1000), separate(PETSC_COMM_WORLD, 1000);
  const int unknowns = 12, rank = world_rank();  // the chain's 4 particles per rank
  std::vector<double> b1(unknowns), b2(unknowns), x1, x2, y1, y2;
  for (int u = 0; u < unknowns; ++u) {
    const double g = unknowns * rank + u;
    b1[u] = std::cos(0.3 * g), b2[u] = std::sin(0.7 * g) + 0.2;
  }
  for (PetscResistanceSolver* s : {&lockstep, &separate}) assemble_chain(*s, 1.0, 2);
  lockstep.solve_two(b1, x1, "first", b2, x2, "second");  // fresh factors: one pass
  separate.solve_two(b1, y1, "first", b2, y2, "second");
  for (PetscResistanceSolver* s : {&lockstep, &separate}) assemble_chain(*s, 1.0, 2, 0.8, false);
  for (int u = 0; u < unknowns; ++u) b1[u] += 3 * std::cos(1.1 * (unknowns * rank + u));
  const thicken_test::LockstepComparison c = thicken_test::compare_lockstep(lockstep, separate, b1, b2, x1, x2);
  EXPECT_GE(std::min(c.lockstep[0].iterations, c.lockstep[1].iterations), 2) << "both iterate with the lagged factor";
  if (rank == 0)
    std::printf("[measured] %d ranks: lockstep %d and %d iterations, against separate solves %.1e and %.1e\n",
                world_size(), c.lockstep[0].iterations, c.lockstep[1].iterations, c.difference[0], c.difference[1]);
  EXPECT_LT(c.difference[0], 1e-12);
  EXPECT_LT(c.difference[1], 1e-12);
}

TEST(CrossRankProduct, LaggedSolvesInSinglePrecisionMeetTheTolerance) {
  PetscOptionsSetValue(nullptr, "-pc_thicken_single_precision_blocks", "0");
  PetscResistanceSolver single(PETSC_COMM_WORLD, 1000);
  PetscOptionsClearValue(nullptr, "-pc_thicken_single_precision_blocks");
  PetscResistanceSolver plain(PETSC_COMM_WORLD, 1000);  // the default: a factor this small has no copy
  const int unknowns = 12, rank = world_rank();
  std::vector<double> b1(unknowns), b2(unknowns), x1, x2, y1, y2;
  for (int u = 0; u < unknowns; ++u) {
    const double g = unknowns * rank + u;
    b1[u] = std::cos(0.3 * g), b2[u] = std::sin(0.7 * g) + 0.2;
  }
  for (PetscResistanceSolver* s : {&single, &plain}) assemble_chain(*s, 1.0, 2);
  EXPECT_EQ(single.single_precision_blocks(), 0);
  EXPECT_EQ(plain.single_precision_blocks(), 70000);
  single.solve_two(b1, x1, "first", b2, x2, "second");
  plain.solve_two(b1, y1, "first", b2, y2, "second");
  EXPECT_TRUE(single.single_precision_passes());
  EXPECT_FALSE(plain.single_precision_passes());
  EXPECT_EQ(single.factor_cost(), 20) << "the lag's factorisation is worth more of the cheaper iterations";
  EXPECT_EQ(plain.factor_cost(), 14);
  EXPECT_EQ(x1, y1) << "a fresh factor's solve is in double";
  EXPECT_EQ(x2, y2);
  for (PetscResistanceSolver* s : {&single, &plain}) assemble_chain(*s, 1.0, 2, 0.8, false);
  for (int u = 0; u < unknowns; ++u) b1[u] += 3 * std::cos(1.1 * (unknowns * rank + u));
  const auto [s1, s2] = single.solve_two(b1, x1, "first", b2, x2, "second");
  const auto [p1, p2] = plain.solve_two(b1, y1, "first", b2, y2, "second");
  EXPECT_EQ(single.lockstep_counts().solved, 1);
  EXPECT_GE(std::min(p1.iterations, p2.iterations), 2) << "both iterate with the lagged factor";
  EXPECT_LE(std::abs(s1.iterations - p1.iterations), 1);
  EXPECT_LE(std::abs(s2.iterations - p2.iterations), 1);
  // Both meet the tolerance on the true residual. The solutions differ by the preconditioner's
  // round-off, under the tolerance (this small system converges far below it; the same
  // code on the same numbers in double would give the same bits).
  double d[6] = {0, 0, 0, 0, 0, 0};  // |x − y|², |y|², |R x − b|², |b|² (first system); the second's |R x − b|², |b|²
  std::vector<double> r1, r2;
  single.multiply(x1, r1);
  single.multiply(x2, r2);
  for (int u = 0; u < unknowns; ++u) {
    d[0] += std::pow(x1[u] - y1[u], 2) + std::pow(x2[u] - y2[u], 2), d[1] += y1[u] * y1[u] + y2[u] * y2[u];
    d[2] += std::pow(r1[u] - b1[u], 2), d[3] += b1[u] * b1[u];
    d[4] += std::pow(r2[u] - b2[u], 2), d[5] += b2[u] * b2[u];
  }
  MPI_Allreduce(MPI_IN_PLACE, d, 6, MPI_DOUBLE, MPI_SUM, PETSC_COMM_WORLD);
  const double difference = std::sqrt(d[0] / d[1]);
  if (rank == 0)
    std::printf("[measured] %d ranks: single-precision passes %d and %d iterations (double %d and %d), solutions %.1e "
                "apart, residuals %.1e and %.1e\n",
                world_size(), s1.iterations, s2.iterations, p1.iterations, p2.iterations, difference,
                std::sqrt(d[2] / d[3]), std::sqrt(d[4] / d[5]));
  EXPECT_GT(difference, 0) << "the lagged passes read the double factor";
  EXPECT_LT(difference, 1e-6);
  EXPECT_LT(std::sqrt(d[2] / d[3]), 2e-7);
  EXPECT_LT(std::sqrt(d[4] / d[5]), 2e-7);
}

// The option's range; a given -thicken_pc_lag_factor_cost stays, and MUMPS's is 5; never without a
// Krylov method (-ksp_type preonly).
TEST(CrossRankProduct, SinglePrecisionPassesNeedAKrylovMethod) {
  expect_solver_refuses("-pc_thicken_single_precision_blocks", "-2",
                        "-pc_thicken_single_precision_blocks: -2 is outside the allowed range [-1, inf)");
  auto factorised = [](PetscResistanceSolver& solver) {  // one assembly and solve
    assemble_chain(solver, 1.0, 2);
    std::vector<double> b(12, 1.0), x;
    solver.solve(b, x, "only");
  };
  PetscOptionsSetValue(nullptr, "-pc_thicken_single_precision_blocks", "0");
  {
    PetscResistanceSolver given(PETSC_COMM_WORLD, 0, 9);  // -thicken_pc_lag_factor_cost 9
    factorised(given);
    EXPECT_TRUE(given.single_precision_passes());
    EXPECT_EQ(given.factor_cost(), 9);
  }
  PetscOptionsSetValue(nullptr, "-pc_factor_mat_solver_type", "mumps");
  {
    PetscResistanceSolver mumps(PETSC_COMM_WORLD, 0);  // PETSc's MUMPS: no copy, the lag's cost 5
    factorised(mumps);
    EXPECT_FALSE(mumps.single_precision_passes());
    EXPECT_EQ(mumps.factor_cost(), 5);
  }
  PetscOptionsClearValue(nullptr, "-pc_factor_mat_solver_type");
  PetscOptionsSetValue(nullptr, "-ksp_type", "preonly");
  {
    PetscResistanceSolver solver(PETSC_COMM_WORLD, 0);
    factorised(solver);
    EXPECT_EQ(solver.single_precision_blocks(), -1);
    EXPECT_FALSE(solver.single_precision_passes());
  }
  PetscOptionsClearValue(nullptr, "-ksp_type");
  PetscOptionsClearValue(nullptr, "-pc_thicken_single_precision_blocks");
}
