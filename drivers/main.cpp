// thicken: stress-controlled simulations of dense shear-thickening suspensions.
// Usage: thicken <command> [options]; options go through PETSc's options database.
#include "commands.hpp"
#include "thicken/held_signals.hpp"
#include "thicken/options.hpp"
#include <petscsys.h>
#include <cstdio>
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
    "  info    version, MPI, PETSc and HDF5, available sparse solvers\n"
    "  help    this text; 'thicken <command> -help' lists every option with its default\n";

const char* kCommands[] = {"run", "pack", "analyze", "sweep", "plot", "bench", "campaign", "info", "help"};

bool is_command(const char* s) {
  for (const char* c : kCommands)
    if (std::strcmp(s, c) == 0) return true;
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

}  // namespace

int main(int argc, char** argv) {
  std::string command = take_command(argc, argv);
  {
    // MPI's threads start with the stop signals blocked, so they reach this thread only
    // (thicken/held_signals.hpp).
    const thicken::HeldSignals held{SIGTERM, SIGUSR1};
    if (PetscInitialize(&argc, &argv, nullptr, kUsage)) return 1;
  }
  int status = 0;
  try {
    if (command == "run") status = thicken::command_run();
    else if (command == "pack") status = thicken::command_pack();
    else if (command == "analyze") status = thicken::command_analyze(argc, argv);
    else if (command == "sweep") status = thicken::command_sweep(argc, argv);
    else if (command == "plot") status = thicken::command_plot(argc, argv);
    else if (command == "bench") status = thicken::command_bench();
    else if (command == "campaign") status = thicken::command_campaign(argc, argv);
    else if (command == "info") status = thicken::command_info();
    else {
      // "help", or no command: the usage, and with -help every option and its default.
      if (thicken::is_root()) std::fputs(kUsage, stdout);
      if (thicken::help_requested()) thicken::read_params();
      thicken::reject_unused_options();
      status = command.empty() && !thicken::help_requested() ? 2 : 0;
      if (status && thicken::is_root()) std::fputs("\nerror: no command given\n", stderr);
    }
  } catch (const std::exception& e) {
    if (thicken::is_root()) std::fprintf(stderr, "thicken: error: %s\n", e.what());
    status = 1;
  }
  PetscFinalize();
  return status;
}
