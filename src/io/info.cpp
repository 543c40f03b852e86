#include "thicken/info.hpp"
#include <hdf5.h>
#include <mpi.h>
#include <petscsys.h>
#include <petscmat.h>
#include <sstream>

namespace thicken {

std::string code_version() { return THICKEN_VERSION; }
std::string code_build() { return THICKEN_BUILD; }

// Constant-initialised (no code runs): the predefined macros of this file's compilation.
const InstructionSets kBuildInstructionSets = {
    {"sse4.2", "avx", "avx2", "fma", "bmi2", "avx512f", "avx512dq", "avx512bw", "avx512vl"},
    {
#ifdef __SSE4_2__
        true,
#else
        false,
#endif
#ifdef __AVX__
        true,
#else
        false,
#endif
#ifdef __AVX2__
        true,
#else
        false,
#endif
#ifdef __FMA__
        true,
#else
        false,
#endif
#ifdef __BMI2__
        true,
#else
        false,
#endif
#ifdef __AVX512F__
        true,
#else
        false,
#endif
#ifdef __AVX512DQ__
        true,
#else
        false,
#endif
#ifdef __AVX512BW__
        true,
#else
        false,
#endif
#ifdef __AVX512VL__
        true,
#else
        false,
#endif
    }};

std::string used_instruction_sets() {
  std::string out;
  for (int k = 0; k < InstructionSets::kCount; ++k)
    if (kBuildInstructionSets.used[k]) out += (out.empty() ? "" : " ") + std::string(kBuildInstructionSets.names[k]);
  return out.empty() ? "generic x86-64" : out;
}

std::string version_info() {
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
      << "Instruction sets: " << used_instruction_sets() << "\n"
      << "MPI ranks: " << size << " (" << mpi << ")\n"
      << "PETSc: " << petsc << "\n"
      << "HDF5: " << maj << "." << min << "." << rel
#ifdef H5_HAVE_PARALLEL
      << " (parallel)"
#endif
      << "\n";
  return out.str();
}

std::string build_info() {
  std::ostringstream out;
  out << version_info() << "Sparse direct solvers in this PETSc:";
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
