// PETSc errors inside the solver modules become exceptions carrying PETSc's code.
#pragma once
#include "thicken/resistance_solver.hpp"
#include <petscmat.h>
#include <petscpc.h>
#include <petscsys.h>
#include <exception>
#include <string>

namespace thicken {

inline void check(PetscErrorCode ierr, const char* where) {
  if (ierr) throw SolveError(std::string("PETSc error ") + std::to_string(ierr) + " in " + where);
}

// For callbacks PETSc calls from C (a preconditioner shell's set-up and application): an
// exception becomes a PETSc error carrying its message.
template <class F>
PetscErrorCode guarded(const char* who, F&& f) {
  try {
    f();
    return 0;
  } catch (const std::exception& e) {
    return PetscError(PETSC_COMM_SELF, __LINE__, who, __FILE__, PETSC_ERR_LIB, PETSC_ERROR_INITIAL, "%s", e.what());
  }
}

// The object a preconditioner shell works with (PCShellSetContext).
template <class T>
T* shell_context(PC pc) {
  T* f = nullptr;
  check(PCShellGetContext(pc, &f), "PCShellGetContext");
  return f;
}

// The set-up of a shell whose context T factorises the preconditioning matrix with
// `std::string T::factor(Mat)` ("" or why it failed): a failure sets PC_FACTOR_NUMERIC_ZEROPIVOT,
// so KSP stops with DIVERGED_PC_FAILED.
template <class T>
PetscErrorCode factor_set_up(PC pc, const char* who) {
  return guarded(who, [&] {
    Mat A, P;
    check(PCGetOperators(pc, &A, &P), "PCGetOperators");
    const bool ok = shell_context<T>(pc)->factor(P).empty();
    check(PCSetFailedReason(pc, ok ? PC_NOERROR : PC_FACTOR_NUMERIC_ZEROPIVOT), "PCSetFailedReason");
  });
}

// A factorisation's -log_view events: the numeric factorisation and its solves.
struct FactorEvents {
  PetscLogEvent factor = 0, solve = 0;
  FactorEvents(const char* factor_name, const char* solve_name) {
    PetscLogEventRegister(factor_name, PC_CLASSID, &factor);
    PetscLogEventRegister(solve_name, PC_CLASSID, &solve);
  }
};

// f(b, x, columns) with this rank's part of the columns of the dense B (read) and X (written)
// as plain arrays, at most 4 (the shells' multi-column solves); `who` names the factorisation.
template <class F>
void with_dense_columns(Mat B, Mat X, const char* who, F&& f) {
  PetscInt columns, ldb, ldx;
  check(MatGetSize(B, nullptr, &columns), "MatGetSize");
  check(MatDenseGetLDA(B, &ldb), "MatDenseGetLDA");
  check(MatDenseGetLDA(X, &ldx), "MatDenseGetLDA");
  if (columns > 4) throw SolveError(std::string(who) + ": at most 4 right-hand sides at once");
  const PetscScalar* b;
  PetscScalar* x;
  check(MatDenseGetArrayRead(B, &b), "MatDenseGetArrayRead");
  check(MatDenseGetArrayWrite(X, &x), "MatDenseGetArrayWrite");
  const double* bc[4];
  double* xc[4];
  for (PetscInt c = 0; c < columns; ++c) bc[c] = b + ldb * c, xc[c] = x + ldx * c;
  f(bc, xc, static_cast<int>(columns));
  check(MatDenseRestoreArrayWrite(X, &x), "MatDenseRestoreArrayWrite");
  check(MatDenseRestoreArrayRead(B, &b), "MatDenseRestoreArrayRead");
}

// f(in, out) on this rank's entries of the vectors in (read) and out (written).
template <class F>
void with_arrays(Vec in, Vec out, F&& f) {
  const PetscScalar* a;
  PetscScalar* b;
  check(VecGetArrayRead(in, &a), "VecGetArrayRead");
  check(VecGetArrayWrite(out, &b), "VecGetArrayWrite");
  f(a, b);
  check(VecRestoreArrayWrite(out, &b), "VecRestoreArrayWrite");
  check(VecRestoreArrayRead(in, &a), "VecRestoreArrayRead");
}

// Makes pc a shell around the object f: set-up, application to one vector and to the columns
// of a dense matrix.
inline void make_shell(PC pc, void* f, const char* name, PetscErrorCode (*set_up)(PC),
                       PetscErrorCode (*apply)(PC, Vec, Vec), PetscErrorCode (*apply_columns)(PC, Mat, Mat)) {
  check(PCSetType(pc, PCSHELL), "PCSetType");
  check(PCShellSetContext(pc, f), "PCShellSetContext");
  check(PCShellSetName(pc, name), "PCShellSetName");
  check(PCShellSetSetUp(pc, set_up), "PCShellSetSetUp");
  check(PCShellSetApply(pc, apply), "PCShellSetApply");
  check(PCShellSetMatApply(pc, apply_columns), "PCShellSetMatApply");
}

}  // namespace thicken
