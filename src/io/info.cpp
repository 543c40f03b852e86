#include "thicken/info.hpp"
#include <hdf5.h>
#include <mpi.h>
#include <petscsys.h>
#include <petscmat.h>
#include <sstream>

namespace thicken {

std::string code_version() { return THICKEN_VERSION; }
std::string code_build() { return THICKEN_BUILD; }

std::string build_info() {
  std::ostringstream out;
  int size = 1;
  MPI_Comm_size(PETSC_COMM_WORLD, &size);
  char mpi_lib[MPI_MAX_LIBRARY_VERSION_STRING];
  int len = 0;
  MPI_Get_library_version(mpi_lib, &len);
  std::string mpi(mpi_lib, len);
  mpi = mpi.substr(0, mpi.find_first_of(",\n"));
  char petsc[256];
  PetscGetVersion(petsc, sizeof petsc);
  unsigned maj, min, rel;
  H5get_libversion(&maj, &min, &rel);
  out << "thicken " << code_version() << " (" << code_build() << " build)\n"
      << "MPI ranks: " << size << " (" << mpi << ")\n"
      << "PETSc: " << petsc << "\n"
      << "HDF5: " << maj << "." << min << "." << rel
#ifdef H5_HAVE_PARALLEL
      << " (parallel)"
#endif
      << "\n"
      << "Sparse direct solvers in this PETSc:";
  MatInitializePackage();
  const char* packages[] = {MATSOLVERMUMPS, MATSOLVERSUPERLU_DIST, MATSOLVERCHOLMOD,
                            MATSOLVERPETSC};
  for (const char* p : packages) {
    PetscBool for_type = PETSC_FALSE, exists = PETSC_FALSE;
    MatSolverTypeGet(p, MATSEQAIJ, MAT_FACTOR_LU, &for_type, &exists, nullptr);
    if (exists) out << " " << p;
  }
  PetscBool hypre = PETSC_FALSE;
#ifdef PETSC_HAVE_HYPRE
  hypre = PETSC_TRUE;
#endif
  out << "\nPreconditioners of note: gamg" << (hypre ? " hypre" : "") << "\n";
  return out.str();
}

}  // namespace thicken
