// Inputs found by the fuzz targets (fuzz/, scripts/fuzz, docs/reliability.md "Fuzzing") that
// once crashed a reader, fed to it again from tests/regression/data/: each must now end in the
// reader's own error.
#include "thicken/campaign.hpp"
#include "thicken/checkpoint.hpp"
#include "thicken/runfile.hpp"
#include <gtest/gtest.h>

#include <chrono>
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <unistd.h>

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

// A copy of the input tests/regression/data/<name> as a checkpoint name under /tmp, with
// `tail` appended.
std::string copy_of(const std::string& name, const std::string& tail = "") {
  const std::string copy = "/tmp/thicken_fuzz_input_" + std::to_string(getpid()) + ".chk.h5";
  std::ifstream in(kData + name, std::ios::binary);
  std::ofstream out(copy, std::ios::binary);
  out << in.rdbuf() << tail;
  return copy;
}

// The checkpoint inputs were found before the checksum trailer was required and have none. A
// copy with a valid trailer appended reaches HDF5 and the checks behind it, as damage done
// before the trailer was computed would.
std::string sealed_copy(const std::string& name) {
  const std::string copy = copy_of(name);
  thicken::append_checksum_trailer(copy);
  return copy;
}

// A checkpoint with a damaged metadata size field: HDF5 asks malloc for ~5e18 bytes (an
// AddressSanitizer report under the fuzzer); without the sanitizer the allocation fails and
// the checkpoint is refused.
TEST(FuzzInputs, CheckpointWithAnAbsurdMetadataSizeIsRefused) {
  const std::string copy = sealed_copy("fuzz_checkpoint_size_field.chk");
  EXPECT_THROW(thicken::read_checkpoint_file(copy), thicken::CheckpointError);
  std::remove(copy.c_str());
}

// A checkpoint whose dataspace claims ~10^16 elements: the reader resized a vector to that
// (std::bad_alloc, not a CheckpointError, so -restart would not fall back to the previous
// checkpoint). A dataset larger than the file, or of rank > 2, is now refused by its shape.
TEST(FuzzInputs, CheckpointDatasetLargerThanTheFileIsRefused) {
  const std::string copy = sealed_copy("fuzz_checkpoint_huge_dataspace.chk");
  try {
    thicken::read_checkpoint_file(copy);
    ADD_FAILURE() << "accepted";
  } catch (const thicken::CheckpointError& e) {
    EXPECT_NE(std::string(e.what()).find("wrong shape"), std::string::npos) << e.what();
  }
  std::remove(copy.c_str());
}

// A campaign with `seeds: 0000050015` (50015 runs): the check for a run made twice compared
// every new run with all before it, ~10^9 string comparisons (a libFuzzer timeout). Now a set;
// more than 100000 runs are refused. The expansion must grow about linearly: 10× the runs in
// well under the 100× that the pairwise check took (best of three of each; a ratio, so that a
// slow machine or the sanitizer build, 36× slower, does not matter).
TEST(FuzzInputs, CampaignWithManySeedsExpandsQuickly) {
  std::ifstream in(kData + "fuzz_campaign_many_seeds.yaml");
  std::stringstream text;
  text << in.rdbuf();
  const std::string many = text.str();
  std::string fewer = many;
  fewer.replace(fewer.find("0000050015"), 10, "0000005001");
  std::size_t runs[2] = {0, 0};
  auto best_time = [&](const std::string& yaml, std::size_t& count) {
    double best = 1e300;
    for (int k = 0; k < 3; ++k) {
      const auto t0 = std::chrono::steady_clock::now();
      count = thicken::parse_campaign(yaml, "many.yaml").runs.size();
      best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    return best;
  };
  const double seconds = best_time(many, runs[0]), tenth = best_time(fewer, runs[1]);
  EXPECT_EQ(runs[0], 50015u);
  EXPECT_EQ(runs[1], 5001u);
  std::printf("[measured] 5001 and 50015 runs expanded in %.4f and %.4f s (ratio %.1f)\n", tenth, seconds,
              seconds / tenth);
  EXPECT_LT(seconds, 40 * tenth);
  try {
    thicken::parse_campaign("surfaces: {a: {}, b: {}}\nphi: [0.7, 0.71]\nstress: [1]\nseeds: 30000\n", "big.yaml");
    ADD_FAILURE() << "120000 runs accepted";
  } catch (const thicken::CampaignError& e) {
    EXPECT_NE(std::string(e.what()).find("more than 100000 runs"), std::string::npos) << e.what();
  }
}

// A checkpoint whose attribute message was damaged so that libhdf5 1.10 reads past a heap
// buffer (H5O__msg_iterate_real, an AddressSanitizer report under the fuzzer). Checkpoints end
// in a checksum trailer over their bytes, checked before HDF5 parses them: with a trailer that
// does not match, or (as this input, in the layout of checkpoints older than the trailer)
// without one, the file is refused without HDF5 seeing it.
TEST(FuzzInputs, DamagedCheckpointIsRefusedBeforeHdf5ParsesIt) {
  const std::string name = "fuzz_checkpoint_attribute_overread.chk";
  // The magic, and a checksum that cannot match.
  const std::string copy = copy_of(name, std::string("thkchk01\0\0\0\0\0\0\0\0", 16));
  try {
    thicken::read_checkpoint_file(copy);
    ADD_FAILURE() << "accepted";
  } catch (const thicken::CheckpointError& e) {
    EXPECT_NE(std::string(e.what()).find("checksum mismatch of the file's bytes"), std::string::npos) << e.what();
  }
  std::remove(copy.c_str());
  try {
    thicken::read_checkpoint_file(kData + name);
    ADD_FAILURE() << "accepted";
  } catch (const thicken::CheckpointError& e) {
    EXPECT_NE(std::string(e.what()).find("no checksum trailer"), std::string::npos) << e.what();
  }
}

}  // namespace
