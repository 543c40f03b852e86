// libFuzzer target: the text configuration reader (read_configuration of a text file: box
// line, then 'x y radius' lines). Every input must end in a Configuration or a RunFileError.
#include "fuzz_input.hpp"
#include "thicken/runfile.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return thicken_fuzz::feed_file<thicken::RunFileError>(data, size, ".txt",
                                                [](const std::string& path) { thicken::read_configuration(path); });
}
