// <output>.log beside the run file: what `thicken run` prints on rank 0 (a restart appends
// to it), opened from the run lock on until the run returns or throws.
#pragma once
#include <cstdio>
#include <string>

namespace thicken {

class RunLogFile {
 public:
  // Not opened where standard output or error already goes to that file (thicken run -output x
  // > x.log, or a campaign's log): it then needs no second writer.
  RunLogFile(const std::string& output, bool append);
  ~RunLogFile();
  RunLogFile(const RunLogFile&) = delete;
  RunLogFile& operator=(const RunLogFile&) = delete;
};

// printf to `stream` and to the open run log.
[[gnu::format(printf, 2, 3)]] void say(FILE* stream, const char* format, ...);
// A line for the run log only.
void log_line(const std::string& text);

}  // namespace thicken
