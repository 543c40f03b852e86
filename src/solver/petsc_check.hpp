// PETSc errors inside the solver modules become exceptions carrying PETSc's code.
#pragma once
#include "thicken/resistance_solver.hpp"
#include <petscsys.h>
#include <string>

namespace thicken {

inline void check(PetscErrorCode ierr, const char* where) {
  if (ierr) throw SolveError(std::string("PETSc error ") + std::to_string(ierr) + " in " + where);
}

}  // namespace thicken
