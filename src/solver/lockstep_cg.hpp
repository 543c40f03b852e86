// Preconditioned CG for two systems with one matrix, R x_c = b_c (c = 0, 1), the two advanced
// together so that while both iterate each product with R and each application of the
// preconditioner serves both columns in one pass (the strain- and force-driven systems of an
// evaluation under stress control). The iterates are those of PETSc's KSPCG with the
// unpreconditioned norm for each column on its own: stop when the recursive residual has
// |b_c − R x_c| ≤ tolerance·|b_c|.
//
// Vectors hold this rank's unknowns of both columns interleaved, unknown u of column c at
// [2u + c], the layout of the block Cholesky's two-column passes and products, so that one rank
// needs no copies between them; dot products are summed over the ranks of comm, both columns
// in one reduction.
#pragma once
#include <mpi.h>
#include <cstddef>
#include <vector>

namespace thicken {

class TwoColumnOperator {
 public:
  virtual ~TwoColumnOperator() = default;
  // w = R p in the columns c with use[c]; the other column of w may be left as it was.
  virtual void multiply(const double* p, double* w, const bool use[2]) = 0;
  // z = M⁻¹ r in the columns c with use[c]; the same for the other column.
  virtual void precondition(const double* r, double* z, const bool use[2]) = 0;
};

struct LockstepResult {
  bool converged = false;  // false: a breakdown (pᵀRp ≤ 0, a NaN) or max_iterations reached
  int iterations[2] = {0, 0};
  double residual[2] = {0, 0};  // the final recursive residual norms |b_c − R x_c|
};

class LockstepCG {
 public:
  // b: the right-hand sides; x: the warm start of column c where warm[c] (unless it is worse
  // than none, |b − R x| > |b|: then from zero, as KSP's correction solve), the solutions on
  // return. Both interleaved, 2·unknowns entries.
  LockstepResult solve(MPI_Comm comm, std::size_t unknowns, const double* b, double* x, const bool warm[2],
                       double tolerance, int max_iterations, TwoColumnOperator& op);

 private:
  std::vector<double> r_, z_, p_, w_;  // residual, preconditioned residual, direction, R p
};

}  // namespace thicken
