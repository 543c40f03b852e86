// How thicken was started: the command line as given, and the options files it names.
// main() records it before PETSc sees the arguments; the run file stores it (/provenance)
// and option errors use it to say in which file and line a YAML key stands.
#pragma once
#include <string>
#include <vector>

namespace thicken {

void record_invocation(int argc, char** argv);
// The command line, each argument quoted for a POSIX shell where it needs it.
std::string invocation_text();
// The files given with -options_file_yaml or -options_file, in order.
std::vector<std::string> options_files();
// "file.yaml:3" for the first options file in which `key` (an option name without '-')
// is a top-level key, or "" when none has it.
std::string options_file_location(const std::string& key);
// Whether `-key` stands on the command line itself.
bool on_command_line(const std::string& key);

}  // namespace thicken
