// Inputs found by the fuzz targets (fuzz/, scripts/fuzz, docs/reliability.md "Fuzzing") that
// once crashed a reader, fed to it again from tests/regression/data/: each must now end in the
// reader's own error.
#include "thicken/checkpoint.hpp"
#include "thicken/runfile.hpp"
#include <gtest/gtest.h>

#include <string>

namespace {

const std::string kData = std::string(THICKEN_SOURCE_DIR) + "/tests/regression/data/";

// A box line "24.5 9e8" (a flipped bit in "9e0"): the pair search's cell grid overflowed int
// (std::length_error out of read_configuration, or a huge allocation).
TEST(FuzzInputs, TextConfigurationWithAHugeBoxIsRefused) {
  try {
    thicken::read_configuration(kData + "fuzz_text_config_huge_box.txt");
    ADD_FAILURE() << "accepted";
  } catch (const thicken::RunFileError& e) {
    EXPECT_NE(std::string(e.what()).find("too large for 2 particles"), std::string::npos) << e.what();
  }
}

// A checkpoint with a damaged metadata size field: HDF5 asks malloc for ~5e18 bytes (an
// AddressSanitizer report under the fuzzer); without the sanitizer the allocation fails and
// the checkpoint is refused.
TEST(FuzzInputs, CheckpointWithAnAbsurdMetadataSizeIsRefused) {
  EXPECT_THROW(thicken::read_checkpoint_file(kData + "fuzz_checkpoint_size_field.chk"), thicken::CheckpointError);
}

}  // namespace
