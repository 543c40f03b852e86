#include "petsc_check.hpp"
#include <cstring>

namespace thicken {

void petsc_call_failed(PetscErrorCode ierr, const char* file, int line, const char* call) {
  // The path from the source tree's src/ on (the compiler's __FILE__ may be absolute).
  const char* src = std::strstr(file, "src/");
  std::string where = src ? src : file;
  const char* text = nullptr;
  char* specific = nullptr;
  PetscErrorMessage(ierr, &text, &specific);
  std::string message = "PETSc error " + std::to_string(ierr);
  if (text) message += std::string(" (") + text + ")";
  message += " in " + std::string(call) + " at " + where + ":" + std::to_string(line);
  if (specific && *specific) message += ": " + std::string(specific);
  throw SolveError(message);
}

}  // namespace thicken
