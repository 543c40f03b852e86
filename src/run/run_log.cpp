#include "thicken/run_log.hpp"
#include "thicken/invocation.hpp"
#include <cstdarg>
#include <sys/stat.h>
#include <unistd.h>

namespace thicken {

namespace {

FILE* run_log = nullptr;

// Whether standard output or error already goes to `path`.
bool terminal_goes_to(const std::string& path) {
  struct stat file, out;
  if (stat(path.c_str(), &file) != 0) return false;
  for (int fd : {STDOUT_FILENO, STDERR_FILENO})
    if (fstat(fd, &out) == 0 && out.st_dev == file.st_dev && out.st_ino == file.st_ino) return true;
  return false;
}

}  // namespace

RunLogFile::RunLogFile(const std::string& output, bool append) {
  if (terminal_goes_to(output + ".log")) return;
  run_log = std::fopen((output + ".log").c_str(), append ? "a" : "w");
  if (run_log) std::fprintf(run_log, "$ %s\n", invocation_text().c_str());
}

RunLogFile::~RunLogFile() {
  if (run_log) std::fclose(run_log);
  run_log = nullptr;
}

void say(FILE* stream, const char* format, ...) {
  va_list args, copy;
  va_start(args, format);
  va_copy(copy, args);
  std::vfprintf(stream, format, args);
  if (run_log) {
    std::vfprintf(run_log, format, copy);
    std::fflush(run_log);
  }
  va_end(copy);
  va_end(args);
}

void log_line(const std::string& text) {
  if (run_log) std::fprintf(run_log, "%s\n", text.c_str());
}

}  // namespace thicken
