// The two-column product with R_FU in one pass (solver/cross_rank_product.cpp across ranks, the
// block Cholesky's SBAIJ storage on one rank), under mpiexec -n 1, 2 and 4: it equals two
// single products (PETSc's MatMult) to round-off, after a new pattern and after a reassembly
// on the same pattern, and a full-storage matrix falls back to MatMult; and the lockstep CG
// that uses it (with the subdomain Cholesky's interleaved solves) takes the iterations of two
// separate KSP solves and gives their solutions.
#include "thicken/petsc_solver.hpp"
#include "systems.hpp"
#include "mpi_world.hpp"
#include "../support/lockstep_comparison.hpp"
#include <gtest/gtest.h>
#include <petscsys.h>
#include <algorithm>
#include <cmath>
#include <vector>

using namespace thicken;

using thicken_test::assemble_chain;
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
