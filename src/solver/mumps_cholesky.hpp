// Sparse Cholesky factorisation of R_FU across ranks by MUMPS, called directly so that it
// eliminates in thicken's order: METIS nested dissection of the particles' pair graph (the
// 3×3 block graph), each particle's three unknowns kept together. PETSc's MUMPS interface
// passes no ordering for a Cholesky factorisation, and MUMPS built without METIS or Scotch (as
// Debian's is) orders with PORD or AMF, whose factors cost 19–22 % more flops at N = 10⁴
// (docs/performance.md).
// MUMPS takes the matrix distributed as this rank's rows; the analysis (ordering and symbolic
// factorisation) runs once per nonzero pattern; right-hand sides and solutions pass through the
// host rank.
#pragma once
#include <petscksp.h>
#include <memory>
#include <string>

namespace thicken {

// Whether this build calls MUMPS directly (cmake found dmumps_c.h and libdmumps).
bool mumps_cholesky_available();

class MumpsCholesky {
 public:
  explicit MumpsCholesky(MPI_Comm comm);
  ~MumpsCholesky();
  MumpsCholesky(const MumpsCholesky&) = delete;
  MumpsCholesky& operator=(const MumpsCholesky&) = delete;

  // The next factor() analyses afresh (the matrix was recreated with another pattern).
  void forget_pattern();
  // Numeric factorisation of the symmetric positive definite A (SBAIJ's upper triangle or a
  // full-storage type; entries below the diagonal are ignored), analysing first when its
  // pattern is new. Collective. Returns "" on success, otherwise why it failed (the same text
  // on every rank); solve() then fills x with Inf.
  std::string factor(Mat A);
  void solve(Vec b, Vec x);  // x = A⁻¹ b with the current factor
  void solve(Mat B, Mat X);  // the columns of the dense B, in one pass over the factor
  const std::string& failure() const;  // why the last factorisation failed ("" if it did not)
  int ordering_used() const;     // MUMPS's INFOG(7): 1 when our ordering was taken
  double factor_flops() const;   // MUMPS's RINFOG(3): flops of the last factorisation

 private:
  struct State;
  std::unique_ptr<State> s_;
};

}  // namespace thicken
