// libFuzzer target: the checkpoint reader (read_checkpoint_file) on mutated copies of a valid
// checkpoint (fuzz/corpus/checkpoint). Every input must end in a Checkpoint or a
// CheckpointError.
#include "fuzz_input.hpp"
#include "thicken/checkpoint.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return thicken_fuzz::feed_file<thicken::CheckpointError>(data, size, ".chk.h5",
                                                [](const std::string& path) { thicken::read_checkpoint_file(path); });
}
