// The resistance problem on PETSc: R_FU as a sparse symmetric matrix with block size 3,
// solved with KSP. Defaults: CG preconditioned by a sparse Cholesky factorisation (PETSc's
// own on AIJ with AMD ordering on one rank, MUMPS on SBAIJ across ranks), refactorised every
// -pc_lag assemblies (a failed lagged solve is refactorised and retried). Every -ksp_*, -pc_*
// and -mat_type option overrides them. The nonzero pattern (and so the symbolic
// factorisation) is kept while the pair list is unchanged.
#pragma once
#include "thicken/resistance_solver.hpp"
#include <petscksp.h>

namespace thicken {

class PetscResistanceSolver : public ResistanceSolver {
 public:
  PetscResistanceSolver(MPI_Comm comm, int pc_lag);
  ~PetscResistanceSolver() override;
  PetscResistanceSolver(const PetscResistanceSolver&) = delete;
  PetscResistanceSolver& operator=(const PetscResistanceSolver&) = delete;

  void begin_assembly(int n, const std::vector<PairIndex>& pattern, bool pattern_changed) override;
  void add_self(int i, double translation, double rotation) override;
  void add_pair(int pair, int i, int j, const Mat6& block) override;
  void end_assembly() override;
  SolveStats solve(const std::vector<double>& rhs, std::vector<double>& x, const char* what) override;
  void multiply(const std::vector<double>& x, std::vector<double>& y) override;

  KSP ksp() const { return ksp_; }

 private:
  MPI_Comm comm_;
  int pc_lag_;
  long since_factor_ = 0;    // assemblies since the last factorisation
  bool lagged_ = false;      // the current preconditioner is an older factor
  MatType default_type_;
  int n_ = -1;
  bool upper_only_ = true;  // SBAIJ (default) or a full-storage type from -mat_type
  Mat A_ = nullptr;
  Vec b_ = nullptr, x_ = nullptr, r_ = nullptr;
  KSP ksp_ = nullptr;
  void create_matrix(int n, const std::vector<PairIndex>& pattern);
  void initial_guess(const std::vector<double>& x);  // into x_, for the rhs in b_
};

// Mirrors the thicken stages (stages.hpp) into PETSc's log, so -log_view shows them.
void install_petsc_stage_hook();

}  // namespace thicken
