// Build and runtime facts for `thicken info` and the run file's /parameters.
#pragma once
#include <string>

namespace thicken {

std::string code_version();
// How this binary was compiled: the CMake build type and ", -march=native" when THICKEN_NATIVE
// optimised it for the build machine's CPU (timings depend on it).
std::string code_build();

// The x86-64 instruction-set extensions the compiler was allowed to use for thicken's code
// (-march=native enables those of the build machine). Plain data, so that the start-up check
// (drivers/cpu_check.cpp, compiled for generic x86-64) can read it before any such instruction.
struct InstructionSets {
  static constexpr int kCount = 9;
  const char* names[kCount];  // as __builtin_cpu_supports spells them
  bool used[kCount];
};
extern const InstructionSets kBuildInstructionSets;
// Those used, separated by spaces, or "generic x86-64" when none is.
std::string used_instruction_sets();
// Version and build of thicken, MPI size and library, PETSc and HDF5 versions (`thicken
// version`), one per line.
std::string version_info();
// Multi-line report: version_info(), then the
// solver packages this PETSc build offers.
std::string build_info();

}  // namespace thicken
