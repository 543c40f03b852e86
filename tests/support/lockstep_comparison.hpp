// The lockstep CG against two separate KSP solves (test_block_cholesky on one rank,
// test_cross_rank_product on 1, 2 and 4): both solvers hold the same lagged factor and
// matrix; the systems R x = b1, b2 are solved from the same warm starts by lockstep.solve_two
// and by separate.solve one after the other.
#pragma once
#include "thicken/petsc_solver.hpp"
#include <gtest/gtest.h>
#include <petscsys.h>
#include <cmath>
#include <vector>

namespace thicken_test {

struct LockstepComparison {
  thicken::SolveStats lockstep[2], separate[2];
  double difference[2];  // |x_lockstep − x_separate| / |x_separate| over all ranks, per system
};

// x1, x2: the warm starts, and the lockstep's solutions on return. Checks that each solver
// factorised once, that the lockstep ran to the end (not given up for the separate solves) and
// took each system's iterations of the separate solves.
inline LockstepComparison compare_lockstep(thicken::PetscResistanceSolver& lockstep,
                                           thicken::PetscResistanceSolver& separate, const std::vector<double>& b1,
                                           const std::vector<double>& b2, std::vector<double>& x1,
                                           std::vector<double>& x2) {
  std::vector<double> y1 = x1, y2 = x2;
  LockstepComparison c;
  std::tie(c.lockstep[0], c.lockstep[1]) = lockstep.solve_two(b1, x1, "first", b2, x2, "second");
  c.separate[0] = separate.solve(b1, y1, "first");
  c.separate[1] = separate.solve(b2, y2, "second");
  EXPECT_EQ(lockstep.factorisations(), 1);
  EXPECT_EQ(separate.factorisations(), 1);
  EXPECT_EQ(lockstep.lockstep_counts().solved, 1);
  EXPECT_EQ(lockstep.lockstep_counts().failed, 0);
  for (int k = 0; k < 2; ++k) EXPECT_EQ(c.lockstep[k].iterations, c.separate[k].iterations) << "system " << k;
  double d[4] = {0, 0, 0, 0};  // |x − y|² and |y|² of both systems
  for (std::size_t u = 0; u < b1.size(); ++u) {
    d[0] += (x1[u] - y1[u]) * (x1[u] - y1[u]), d[1] += y1[u] * y1[u];
    d[2] += (x2[u] - y2[u]) * (x2[u] - y2[u]), d[3] += y2[u] * y2[u];
  }
  MPI_Allreduce(MPI_IN_PLACE, d, 4, MPI_DOUBLE, MPI_SUM, PETSC_COMM_WORLD);
  c.difference[0] = std::sqrt(d[0] / d[1]);
  c.difference[1] = std::sqrt(d[2] / d[3]);
  return c;
}

}  // namespace thicken_test
