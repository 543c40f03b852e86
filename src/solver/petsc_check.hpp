// PETSc errors inside the solver modules become exceptions carrying PETSc's code and message,
// and exceptions inside PETSc's callbacks PETSc errors.
#pragma once
#include "thicken/resistance_solver.hpp"
#include <petscmat.h>
#include <petscpc.h>
#include <petscsys.h>
#include <exception>
#include <string>

namespace thicken {

// THICKEN_PETSC_CALL(PetscFunction(...)): a PETSc error becomes a SolveError naming the code,
// PETSc's message, the call and where it was made (file:line).
#define THICKEN_PETSC_CALL(...) ::thicken::petsc_call((__VA_ARGS__), __FILE__, __LINE__, #__VA_ARGS__)

[[noreturn]] void petsc_call_failed(PetscErrorCode ierr, const char* file, int line, const char* call);

inline void petsc_call(PetscErrorCode ierr, const char* file, int line, const char* call) {
  if (ierr) petsc_call_failed(ierr, file, line, call);
}

// For callbacks PETSc calls from C (the thicken PC's operations, a MATOP_MULT): an exception
// becomes a PETSc error carrying its message.
template <class F>
PetscErrorCode guarded(const char* who, F&& f) {
  try {
    f();
    return 0;
  } catch (const std::exception& e) {
    return PetscError(PETSC_COMM_SELF, __LINE__, who, __FILE__, PETSC_ERR_LIB, PETSC_ERROR_INITIAL, "%s", e.what());
  }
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
// as plain arrays, at most 4 (the thicken PC's multi-column solves); `who` names the factorisation.
template <class F>
void with_dense_columns(Mat B, Mat X, const char* who, F&& f) {
  PetscInt columns, ldb, ldx;
  THICKEN_PETSC_CALL(MatGetSize(B, nullptr, &columns));
  THICKEN_PETSC_CALL(MatDenseGetLDA(B, &ldb));
  THICKEN_PETSC_CALL(MatDenseGetLDA(X, &ldx));
  if (columns > 4) throw SolveError(std::string(who) + ": at most 4 right-hand sides at once");
  const PetscScalar* b;
  PetscScalar* x;
  THICKEN_PETSC_CALL(MatDenseGetArrayRead(B, &b));
  THICKEN_PETSC_CALL(MatDenseGetArrayWrite(X, &x));
  const double* bc[4];
  double* xc[4];
  for (PetscInt c = 0; c < columns; ++c) bc[c] = b + ldb * c, xc[c] = x + ldx * c;
  f(bc, xc, static_cast<int>(columns));
  THICKEN_PETSC_CALL(MatDenseRestoreArrayWrite(X, &x));
  THICKEN_PETSC_CALL(MatDenseRestoreArrayRead(B, &b));
}

// f(in, out) on this rank's entries of the vectors in (read) and out (written).
template <class F>
void with_arrays(Vec in, Vec out, F&& f) {
  const PetscScalar* a;
  PetscScalar* b;
  THICKEN_PETSC_CALL(VecGetArrayRead(in, &a));
  THICKEN_PETSC_CALL(VecGetArrayWrite(out, &b));
  f(a, b);
  THICKEN_PETSC_CALL(VecRestoreArrayWrite(out, &b));
  THICKEN_PETSC_CALL(VecRestoreArrayRead(in, &a));
}

}  // namespace thicken
