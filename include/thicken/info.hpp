// Build and runtime facts for `thicken info` and the run file's /parameters.
#pragma once
#include <string>

namespace thicken {

std::string code_version();
// How this binary was compiled: the CMake build type and ", -march=native" when THICKEN_NATIVE
// optimised it for the build machine's CPU (timings depend on it).
std::string code_build();
// Multi-line report: version, MPI size and library, PETSc and HDF5 versions, and the
// solver packages this PETSc build offers.
std::string build_info();

}  // namespace thicken
