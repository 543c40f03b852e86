// `thicken plot <sweep output dir | sweep.h5 | run file>`: the figures of a sweep
// (share/plotting/plot_sweep.py) or of one analysed run (share/plotting/plot_run.py), drawn
// by a Python with numpy, h5py and matplotlib: $THICKEN_PYTHON, else /usr/bin/python3, else
// the first python3 on PATH that imports the three (docs/analysis.md §17).
#include "commands.hpp"
#include "thicken/options.hpp"
#include <petscsys.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

extern char** environ;

namespace thicken {

namespace {

bool is_dir(const std::string& p) {
  struct stat st;
  return stat(p.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}
bool is_file(const std::string& p) {
  struct stat st;
  return stat(p.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

// Runs argv[0] (searched on PATH) with the arguments; its exit status, or -1 when it could
// not start or a signal ended it. `quiet` sends its output to /dev/null.
int spawn(const std::vector<std::string>& args, bool quiet) {
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  if (quiet) {
    posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", 01 /* O_WRONLY */, 0);
    posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", 01, 0);
  }
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) return -1;
  int status = 0;
  if (waitpid(pid, &status, 0) < 0) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

bool imports_modules(const std::string& python) {
  return spawn({python, "-c", "import numpy, h5py, matplotlib"}, true) == 0;
}

// The interpreter: THICKEN_PYTHON (must work), else /usr/bin/python3, else python3 on PATH.
std::string find_python() {
  if (const char* env = std::getenv("THICKEN_PYTHON"); env && *env) {
    if (!imports_modules(env))
      throw OptionError(std::string("thicken plot: THICKEN_PYTHON=") + env +
                        " cannot import numpy, h5py and matplotlib");
    return env;
  }
  for (const char* candidate : {"/usr/bin/python3", "python3"})
    if (imports_modules(candidate)) return candidate;
  throw OptionError(
      "thicken plot: no Python that imports numpy, h5py and matplotlib (tried /usr/bin/python3 and python3 on "
      "PATH); install python3-numpy python3-h5py python3-matplotlib or set THICKEN_PYTHON=<python>");
}

std::string plotting_dir() {
  if (const char* env = std::getenv("THICKEN_PLOTTING_DIR"); env && *env) return env;
  return std::string(THICKEN_SOURCE_DIR) + "/share/plotting";
}

void print_help() {
  std::printf(
      "thicken plot <sweep output directory | sweep.h5 | run.h5> [options]: figures (PNG and PDF)\n"
      "  a directory with sweep.h5 (or sweep.h5 itself): share/plotting/plot_sweep.py -> <dir>/sweep.<figure>.*\n"
      "  an analysed run file: share/plotting/plot_run.py -> <run>.<figure>.*\n"
      "  -plot_output <dir>: write the figures there instead\n"
      "  -format <png,pdf>: comma-separated formats (png, pdf, svg, eps)\n"
      "Python: $THICKEN_PYTHON, else /usr/bin/python3, else python3 on PATH (needs numpy, h5py, matplotlib);\n"
      "scripts from $THICKEN_PLOTTING_DIR, else %s\n",
      plotting_dir().c_str());
}

}  // namespace

int command_plot(int argc, char** argv) {
  std::string outdir, formats = "png,pdf";
  option_string("-plot_output", outdir);
  option_string("-format", formats);
  if (help_requested()) {
    if (is_root()) print_help();
    reject_unused_options();
    return 0;
  }
  reject_unused_options();
  const std::vector<std::string> args = bare_arguments(argc, argv);
  if (args.size() != 1)
    throw OptionError("thicken plot: give one sweep output directory or run file (thicken plot <dir | run.h5>)");
  std::string target = args.front(), script = "plot_sweep.py";
  if (is_dir(target)) {
    if (!is_file(target + "/sweep.h5"))
      throw OptionError("thicken plot: '" + target + "' has no sweep.h5 (make it with thicken sweep <runs> -sweep_output " +
                        target + ")");
  } else if (is_file(target)) {
    const std::string name = target.substr(target.find_last_of('/') + 1);
    if (name == "sweep.h5") {
      const auto slash = target.find_last_of('/');
      target = slash == std::string::npos ? "." : target.substr(0, slash);
    } else {
      script = "plot_run.py";
    }
  } else {
    throw OptionError("thicken plot: '" + target + "': no such file or directory");
  }
  if (!is_root()) return 0;
  const std::string python = find_python();
  const std::string path = plotting_dir() + "/" + script;
  if (!is_file(path)) throw OptionError("thicken plot: " + path + " not found (set THICKEN_PLOTTING_DIR)");
  std::vector<std::string> cmd = {python, path, target, "--format", formats};
  if (!outdir.empty()) {
    cmd.push_back("-o");
    cmd.push_back(outdir);
  }
  std::fflush(stdout);
  const int status = spawn(cmd, false);
  if (status != 0) std::fprintf(stderr, "thicken plot: %s %s failed (exit status %d)\n", python.c_str(), script.c_str(), status);
  return status == 0 ? 0 : (status > 0 ? status : 1);
}

}  // namespace thicken
