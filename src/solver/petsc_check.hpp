// PETSc errors inside the solver modules become exceptions carrying PETSc's code.
#pragma once
#include "thicken/resistance_solver.hpp"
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

}  // namespace thicken
