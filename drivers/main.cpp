// thicken: stress-controlled simulations of dense shear-thickening suspensions.
// Usage: thicken <command> [options]; options go through PETSc's options database.
#include "commands.hpp"
#include "thicken/held_signals.hpp"
#include "thicken/help.hpp"
#include "thicken/invocation.hpp"
#include "thicken/options.hpp"
#include <petscsys.h>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

namespace {

const char* kUsage =
    "thicken — simulations of dense shear-thickening suspensions (2D, Stokes, Lees–Edwards)\n"
    "\n"
    "usage: thicken <command> [-option value ...] [-options_file_yaml file.yaml]\n"
    "\n"
    "commands:\n"
    "  run     pack (or read -init) and shear at imposed -stress or -shear_rate; writes <output>.h5\n"
    "  pack    write a random overlap-free packing to <output>.h5 (-N, -phi, -seed, -mixture)\n"
    "  analyze steady-state statistics of a run file -> /analysis, <run>.analysis.json, CSV tables\n"
    "  sweep   cross-run products of many run files: phi_m(stress) fits, flow curves, states -> CSV, JSON, HDF5\n"
    "  plot    figures (PNG, PDF) of a sweep output directory or of an analysed run file\n"
    "  bench   time a fixed number of steps of a sheared state: per step, per stage, per strain\n"
    "  campaign <file.yaml> [run|status|slurm]  run, follow or submit the runs of a campaign file\n"
    "  export  a snapshot of a run file for OVITO: extended XYZ or a LAMMPS dump (-format xyz|lammps)\n"
    "  info    version, MPI, PETSc and HDF5, available sparse solvers\n"
    "  version version, build and linked library versions (also --version)\n"
    "  help    this text; 'thicken help <command>' (or thicken <command> -help, --help, -h) lists its\n"
    "          options with default, unit and range; -help_petsc adds PETSc's own\n";

const char* kCommands[] = {"run", "pack", "export", "analyze", "sweep", "plot", "bench", "campaign", "info", "version", "help"};

bool is_command(const std::string& s) {
  for (const char* c : kCommands)
    if (s == c) return true;
  return false;
}

// The command is the first bare word that is not the value of an option: argv[1], or a
// word following another bare word (thicken -N 10 run).
std::string take_command(int& argc, char** argv) {
  for (int k = 1; k < argc; ++k) {
    const bool bare = argv[k][0] != '-';
    const bool after_value = k == 1 || argv[k - 1][0] != '-';
    if (bare && after_value && is_command(argv[k])) {
      std::string cmd = argv[k];
      for (int m = k; m + 1 < argc; ++m) argv[m] = argv[m + 1];
      --argc;
      return cmd;
    }
  }
  return "";
}

// Removes argv[k]; returns true.
bool drop(int& argc, char** argv, int k) {
  for (int m = k; m + 1 < argc; ++m) argv[m] = argv[m + 1];
  --argc;
  return true;
}

// What main() takes from the arguments before PETSc sees them: thicken's help and version
// flags (PETSc's -help would print its banner and every option of its own; -help_petsc asks
// for that), and `help <command>`.
struct Request {
  std::string command;
  bool help = false, petsc_help = false;
};

Request take_request(int& argc, char** argv) {
  Request r;
  r.command = take_command(argc, argv);
  for (int k = 1; k < argc;) {
    const std::string a = argv[k];
    if (a == "-h" || a == "--help" || a == "-help") r.help = drop(argc, argv, k);
    else if (a == "--version" || a == "-version") drop(argc, argv, k), r.command = "version";
    else if (a == "-help_petsc") r.help = r.petsc_help = true, argv[k++] = const_cast<char*>("-help");
    else ++k;
  }
  if (r.command == "help") {  // thicken help run
    r.help = true;
    r.command = argc > 1 && is_command(argv[1]) ? argv[1] : "";
    if (!r.command.empty()) drop(argc, argv, 1);
  }
  return r;
}

// Rank 0 of an MPI launch, or a plain process (before MPI is started).
bool launch_root() {
  for (const char* v : {"OMPI_COMM_WORLD_RANK", "PMI_RANK", "PMIX_RANK"})
    if (const char* r = std::getenv(v)) return std::strcmp(r, "0") == 0;
  return true;
}

// Mistakes that need no PETSc to be told: an unknown command, an options file that cannot be
// read (PETSc would stop with its error dump). The message, or "".
std::string argument_error(int argc, char** argv, const std::string& command) {
  if (command.empty() && argc > 1 && argv[1][0] != '-') {
    std::vector<std::string> names(std::begin(kCommands), std::end(kCommands));
    const std::string near = thicken::nearest(argv[1], names);
    return std::string("unknown command '") + argv[1] + "'" + (near.empty() ? "" : "; did you mean '" + near + "'?") +
           " ('thicken help' lists the commands)";
  }
  for (const std::string& f : thicken::options_files())
    if (!std::ifstream(f)) return "options file '" + f + "' (-options_file_yaml) cannot be read: " + std::strerror(errno);
  return "";
}

void parameter_help(const std::string& command) {
  if (!thicken::is_root()) return;
  std::printf("usage: thicken %s [-option value ...] [-options_file_yaml file.yaml]\n\n%s", command.c_str(),
              thicken::options_help().c_str());
}

}  // namespace

int main(int argc, char** argv) {
  thicken::record_invocation(argc, argv);
  const Request request = take_request(argc, argv);
  const std::string& command = request.command;
  if (const std::string bad = argument_error(argc, argv, command); !bad.empty()) {
    if (launch_root()) std::fprintf(stderr, "thicken: error: %s\n", bad.c_str());
    return 2;
  }
  {
    // MPI's threads start with the stop signals blocked, so they reach this thread only
    // (thicken/held_signals.hpp).
    const thicken::HeldSignals held{SIGTERM, SIGUSR1, SIGINT};
    if (PetscInitialize(&argc, &argv, nullptr, kUsage)) return 1;
  }
  thicken::request_help(request.help, request.petsc_help);
  // The options of run, pack and bench are the parameter table's; bench adds its own, and
  // -help_petsc lets the command go on to show PETSc's (its solver reads them).
  const bool table_help = request.help && (command == "run" || command == "pack" || command == "bench");
  int status = 0;
  try {
    if (table_help) parameter_help(command);
    if (table_help && !request.petsc_help && command != "bench") status = 0;
    else if (command == "run") status = thicken::command_run();
    else if (command == "pack") status = thicken::command_pack();
    else if (command == "export") status = thicken::command_export(argc, argv);
    else if (command == "analyze") status = thicken::command_analyze(argc, argv);
    else if (command == "sweep") status = thicken::command_sweep(argc, argv);
    else if (command == "plot") status = thicken::command_plot(argc, argv);
    else if (command == "bench") status = thicken::command_bench();
    else if (command == "campaign") status = thicken::command_campaign(argc, argv);
    else if (command == "info") status = thicken::command_info();
    else if (command == "version") status = thicken::command_version();
    else {
      // "help", or no command: the commands.
      if (thicken::is_root()) std::fputs(kUsage, stdout);
      thicken::reject_unused_options();
      status = command.empty() && !request.help ? 2 : 0;
      if (status && thicken::is_root()) std::fputs("\nerror: no command given\n", stderr);
    }
  } catch (const std::exception& e) {
    if (thicken::is_root()) std::fprintf(stderr, "thicken: error: %s\n", e.what());
    status = 1;
  }
  PetscFinalize();
  return status;
}
