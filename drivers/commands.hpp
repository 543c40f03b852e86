// The subcommands of the `thicken` executable. Each returns the process exit status.
#pragma once
#include "thicken/exit_status.hpp"
#include "thicken/ranks.hpp"
#include "thicken/params.hpp"
#include "thicken/runfile.hpp"
#include <functional>

namespace thicken {

int command_info();
int command_version();
// The run file is the bare argument; -format xyz|lammps, -snapshot k or -strain g.
int command_export(int argc, char** argv);
int command_pack();
int command_run();
int command_bench();
// The run file is -file or the bare argument among argv that is no option's value.
int command_analyze(int argc, char** argv);
// The campaign file and action are the bare arguments among argv (thicken campaign f.yaml run).
int command_campaign(int argc, char** argv);
// Run files and directories, and the plot target, are the bare arguments.
int command_sweep(int argc, char** argv);
int command_plot(int argc, char** argv);

// The exit statuses of `thicken run`: src/run/exit_status.hpp; the rank helpers (is_root,
// on_root, …): src/run/ranks.hpp.

// Packs (or reads -init) the initial configuration for the parameters.
Configuration initial_configuration(const Params& p);
// Whether -help, --help, -h or `thicken help <command>` asked for the options (main() takes
// them from the arguments, so that PETSc prints nothing), and -help_petsc for PETSc's too.
void request_help(bool help, bool petsc);
bool help_requested();
bool petsc_help_requested();

}  // namespace thicken
