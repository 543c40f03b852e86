// Start-up check that this CPU has every instruction-set extension the build used
// (-march=native on another machine: THICKEN_NATIVE). Without it such a binary dies of
// SIGILL ("illegal instruction") with no word on why. This file is compiled for generic
// x86-64 (CMakeLists.txt) and calls only libc, so that nothing here executes an instruction
// the CPU may lack; it runs as an early constructor, before the C++ static initialisers.
// THICKEN_TEST_CPU_LACKS=<name> pretends the CPU lacks that extension (for the tests).
#include "thicken/info.hpp"
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <unistd.h>

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
namespace {

// By name, because __builtin_cpu_supports takes only string literals. A name of
// kBuildInstructionSets missing here counts as lacking, which the tests would show at once.
bool cpu_has(const char* name) {
#define THICKEN_CPU_HAS(set) \
  if (std::strcmp(name, set) == 0) return __builtin_cpu_supports(set);
  THICKEN_CPU_HAS("sse4.2")
  THICKEN_CPU_HAS("avx")
  THICKEN_CPU_HAS("avx2")
  THICKEN_CPU_HAS("fma")
  THICKEN_CPU_HAS("bmi2")
  THICKEN_CPU_HAS("avx512f")
  THICKEN_CPU_HAS("avx512dq")
  THICKEN_CPU_HAS("avx512bw")
  THICKEN_CPU_HAS("avx512vl")
#undef THICKEN_CPU_HAS
  return false;
}

__attribute__((constructor(101))) void check_instruction_sets() {
  __builtin_cpu_init();  // required before __builtin_cpu_supports in a constructor
  const thicken::InstructionSets& b = thicken::kBuildInstructionSets;
  const char* pretend = std::getenv("THICKEN_TEST_CPU_LACKS");
  char missing[128] = "";
  for (int k = 0; k < thicken::InstructionSets::kCount; ++k) {
    const bool lacks = !cpu_has(b.names[k]) || (pretend && std::strcmp(pretend, b.names[k]) == 0);
    if (b.used[k] && lacks) {
      std::strncat(missing, " ", sizeof missing - std::strlen(missing) - 1);
      std::strncat(missing, b.names[k], sizeof missing - std::strlen(missing) - 1);
    }
  }
  if (missing[0] == '\0') return;
  std::fprintf(stderr,
               "thicken: this binary was built for a CPU with%s, which this CPU lacks (built with "
               "-march=native on another machine). Rebuild on a node like this one, or configure "
               "with -DTHICKEN_NATIVE=OFF for a binary that runs on any x86-64 CPU.\n",
               missing);
  _exit(1);
}

}  // namespace
#endif
