// Shared by the libFuzzer targets fuzz/fuzz_<reader>.cpp (docs/reliability.md, "Fuzzing"):
// readers that take a path get the input through a file of this process.
#pragma once
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>
#include <unistd.h>

namespace thicken_fuzz {

// Writes the input to /tmp/thicken_fuzz_<pid><suffix> (the same file every time) and returns
// its path.
inline std::string input_file(const std::uint8_t* data, std::size_t size, const char* suffix) {
  static const std::string path = "/tmp/thicken_fuzz_" + std::to_string(getpid()) + suffix;
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return path;
  if (size) std::fwrite(data, 1, size, f);
  std::fclose(f);
  return path;
}

// Feeds the input to read(path) through that file; an Error is the reader's expected answer to
// a bad input, anything else (another exception, a crash, a sanitizer report) a finding.
template <class Error, class Read>
int feed_file(const std::uint8_t* data, std::size_t size, const char* suffix, Read read) {
  const std::string path = input_file(data, size, suffix);
  try {
    read(path);
  } catch (const Error&) {
  }
  return 0;
}

}  // namespace thicken_fuzz
