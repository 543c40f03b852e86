// The subcommands of the `thicken` executable. Each returns the process exit status.
#pragma once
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

// Exit status of a run stopped by a fatal numerical fault (NaN, failed solve).
constexpr int kExitFault = 3;
// Exit status of a run stopped by SIGTERM or SIGUSR1 after writing its checkpoint: continue
// it with -restart (EX_TEMPFAIL of sysexits.h; jobscripts/ resubmit on it).
constexpr int kExitInterrupted = 75;
// Exit status of a run stopped by SIGINT (Ctrl-C), after its checkpoint as for SIGTERM, or at
// once by a second SIGINT: 128 + SIGINT, as a shell reports a process ended by it.
constexpr int kExitUserInterrupt = 130;
// Exit status of a run stopped because its run file could not be written (disk full, file-size
// limit): the last checkpoint is kept; continue with -restart once there is room (EX_IOERR).
constexpr int kExitOutput = 74;

// Packs (or reads -init) the initial configuration for the parameters.
Configuration initial_configuration(const Params& p);
// Whether -help, --help, -h or `thicken help <command>` asked for the options (main() takes
// them from the arguments, so that PETSc prints nothing), and -help_petsc for PETSc's too.
void request_help(bool help, bool petsc);
bool help_requested();
bool petsc_help_requested();
bool is_root();
int world_rank_count();

// `text` of rank `from`, on every rank.
std::string broadcast_text(std::string text, int from);

// Runs fn on rank 0 only (file output, locks); an exception there is raised on every rank
// with the same message (a RunFileError as a RunFileError), so that all ranks stop together
// instead of waiting for rank 0.
void on_root(const std::function<void()>& fn);

}  // namespace thicken
