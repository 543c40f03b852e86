// PETSc errors inside the solver modules become exceptions carrying PETSc's code.
#pragma once
#include "thicken/resistance_solver.hpp"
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

// A factorisation's -log_view events: the numeric factorisation and its solves.
struct FactorEvents {
  PetscLogEvent factor = 0, solve = 0;
  FactorEvents(const char* factor_name, const char* solve_name) {
    PetscLogEventRegister(factor_name, PC_CLASSID, &factor);
    PetscLogEventRegister(solve_name, PC_CLASSID, &solve);
  }
};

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
