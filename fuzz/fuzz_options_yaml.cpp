// libFuzzer target: the YAML options path of `thicken run -options_file_yaml f.yaml`: PETSc's
// YAML reader fills the options database, thicken's read_params reads and validates it.
// Every input must end in Params, an OptionError, or a PETSc error code (returned, not
// aborting: PetscReturnErrorHandler).
#include "thicken/options.hpp"
#include <petscsys.h>
#include <cstddef>
#include <cstdint>
#include <string>

extern "C" int LLVMFuzzerInitialize(int* argc, char*** argv) {
  (void)argc;
  (void)argv;  // libFuzzer's flags are not PETSc options
  PetscInitialize(nullptr, nullptr, nullptr, nullptr);
  PetscPushErrorHandler(PetscReturnErrorHandler, nullptr);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  if (text.find('\0') != std::string::npos) return 0;  // a C string: the file ends at a NUL
  PetscOptionsClear(nullptr);
  if (PetscOptionsInsertStringYAML(nullptr, text.c_str()) == 0) {
    try {
      thicken::read_params();
    } catch (const thicken::OptionError&) {
    }
  }
  PetscOptionsClear(nullptr);
  return 0;
}
