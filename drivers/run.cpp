// `thicken run`: the options, the restart, the system and the run file, wired to the run loop
// (src/run: the Runner and its observers).
#include "commands.hpp"
#include "thicken/checkpoint_policy.hpp"
#include "thicken/jam_watch.hpp"
#include "thicken/progress_reporter.hpp"
#include "thicken/run_log.hpp"
#include "thicken/run_output.hpp"
#include "thicken/runner.hpp"
#include "thicken/snapshot_writer.hpp"
#include "thicken/steady_state.hpp"
#include "thicken/stop_signals.hpp"
#include "thicken/timeseries_recorder.hpp"
#include "thicken/checkpoint.hpp"
#include "thicken/options.hpp"
#include "thicken/packing.hpp"
#include "thicken/petsc_solver.hpp"
#include "thicken/run_lock.hpp"
#include "thicken/spatial_domain.hpp"
#include "thicken/stages.hpp"
#include <petscsys.h>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <sys/stat.h>

namespace thicken {

namespace {

std::string format_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

std::string string_option(const char* name) {
  char buf[PETSC_MAX_PATH_LEN] = "";
  PetscBool set = PETSC_FALSE;
  PetscOptionsGetString(nullptr, nullptr, name, buf, sizeof buf, &set);
  return set ? buf : "";
}

// The parameters of a restart: the checkpoint's, with the options given now on top. Only those
// the parameter table marks may_change_on_restart may differ: the target strain (to extend the
// run), options that affect nothing but output, the decomposition's (results agree across
// decompositions to round-off) and the overlap fault bound (to continue past a fault).
Params restart_params(const Checkpoint& ck, const std::string& path) {
  Params p = read_params(ck.params);
  std::string bad, may_change;
  for (const ParameterDifference& d : differing_parameters(p, ck.params)) {
    if (find_parameter(d.name)->may_change_on_restart) continue;
    bad += (d.name == "control" ? " stress/rate control (-stress, -shear_rate): " : " -" + d.name + " ") +
           d.a + " (checkpoint: " + d.b + ")";
  }
  for (const ParamSpec& s : parameter_table())
    if (s.stored && s.may_change_on_restart) may_change += std::string(may_change.empty() ? " -" : ", -") + s.name;
  if (!bad.empty())
    throw OptionError("option(s) contradicting the checkpoint '" + path + "':" + bad +
                      ". A restart continues the same run: only" + may_change + " may change");
  const std::string output = output_of_checkpoint(path);
  if (p.output != ck.params.output && p.output != output)
    throw OptionError("option -output " + p.output + " contradicts the checkpoint '" + path +
                      "', which continues the run '" + output + "'");
  p.output = output;
  if (!(p.strain > ck.box.strain))
    throw OptionError("the checkpoint '" + path + "' is at strain " + format_number(ck.box.strain) +
                      ", at or beyond -strain " + format_number(p.strain) + ": give a larger -strain to extend the run");
  return p;
}

double strain_option() {
  PetscReal v = 0;
  PetscBool set = PETSC_FALSE;
  PetscOptionsGetReal(nullptr, nullptr, "-strain", &v, &set);
  return set ? v : 0;
}

// The checkpoint to continue from. A completed run's last checkpoint is its final state, which
// its last step, shortened to end on -strain, reached; the previous one is the state before
// that step. Extended to a larger -strain, the run continues from the latter, as a run
// straight to that strain would have gone on (bit for bit).
CheckpointRead restart_checkpoint(const std::string& path) {
  CheckpointRead r = read_checkpoint(path);
  const Checkpoint& last = r.checkpoint;
  if (last.box.strain != last.params.strain || !(strain_option() > last.box.strain)) return r;
  const std::string previous = previous_checkpoint_path(output_of_checkpoint(r.path));
  try {
    Checkpoint before = read_checkpoint_file(previous);
    if (before.run_id != last.run_id || before.step + 1 != last.step) return r;
    return {std::move(before), previous, ""};
  } catch (const CheckpointError&) {
    return r;  // continued from the final state: the same run to round-off, not bit for bit
  }
}

bool file_exists(const std::string& path) {
  struct stat st;
  return stat(path.c_str(), &st) == 0;
}

// The parameters of the run and, with -restart, the checkpoint it continues. -restart is read
// first: the checkpoint supplies the defaults of every other option.
struct RunRequest {
  std::optional<CheckpointRead> resumed;
  Params p;
};

RunRequest read_run_request() {
  RunRequest r;
  const std::string restart = string_option("-restart");
  if (!restart.empty()) {
    r.resumed = restart_checkpoint(restart);
    if (!r.resumed->warning.empty() && is_root())
      std::fprintf(stderr, "thicken: warning: %s\n", r.resumed->warning.c_str());
  }
  r.p = r.resumed ? restart_params(r.resumed->checkpoint, restart) : read_params();
  return r;
}

// The lock of the run, on rank 0 (held until the run returns, by success or by error); a new
// run refuses, before any work, to replace an existing run file without -force (RunFile
// refuses too).
std::unique_ptr<RunLock> take_lock(const RunRequest& r) {
  const Params& p = r.p;
  std::unique_ptr<RunLock> lock;
  on_root([&] {
    check_output_directory(p.output);
    lock = std::make_unique<RunLock>(p.output);
    const std::string run_path = p.output + ".h5";
    if (!r.resumed && !p.force && file_exists(run_path)) {
      std::string hint;
      if (file_exists(checkpoint_path(p.output)) || file_exists(previous_checkpoint_path(p.output)))
        hint = ", or continue that run with -restart " + checkpoint_path(p.output);
      throw RunFileError("'" + run_path + "' exists; refusing to overwrite it (give -force to replace it, "
                         "or another -output" + hint + ")");
    }
  });
  return lock;
}

// The start state on every rank (each keeps its part): the checkpoint's, or the packing or
// -init file distributed; returns the run loop's bookkeeping to continue from.
RunBookkeeping start_state(const RunRequest& r, State& s, Dynamics& dyn, PetscResistanceSolver& solver,
                           SpatialDomain& domain) {
  if (r.resumed) {
    restore_checkpoint(r.resumed->checkpoint, s, dyn, solver, domain);
    return r.resumed->checkpoint.run;
  }
  const Configuration c = initial_configuration(r.p);
  State whole(r.p);
  whole.box = c.box;
  whole.particles = c.particles;
  domain.distribute(whole, s);
  return {};
}

// The run file on rank 0 (null elsewhere): reopened to append after the checkpoint's rows and
// snapshots, or created; with its /parameters.
std::unique_ptr<RunFile> open_run_file(const RunRequest& r, const RunBookkeeping& book) {
  const Params& p = r.p;
  std::unique_ptr<RunFile> file;
  on_root([&] {
    const std::string run_path = p.output + ".h5";
    if (r.resumed) {
      file = std::make_unique<RunFile>(run_path, RunFileAppend{book.timeseries_rows, book.snapshots,
                                                               r.resumed->checkpoint.run_id});
    } else {
      file = std::make_unique<RunFile>(run_path, p.force);
      // Checkpoints of that name belong to a run this file replaces: a restart must not find them.
      for (const std::string& old : {checkpoint_path(p.output), previous_checkpoint_path(p.output),
                                     checkpoint_path(p.output) + ".tmp"})
        std::remove(old.c_str());
    }
    file->write_parameters(p, world_rank_count());
  });
  return file;
}

// The first lines: the system (or the restart), the solver and the decomposition. Collective.
void print_start(const RunRequest& r, const State& s, int N, const SpatialDomain& domain,
                 const PetscResistanceSolver& solver) {
  const Params& p = r.p;
  double covered = 0;
  for (int i = 0; i < s.particles.owned(); ++i) covered += kPi * s.particles.radius[i] * s.particles.radius[i];
  const double phi_now = domain.sum(covered) / s.box.area();
  const double imbalance = domain.imbalance(s.particles);
  if (!is_root()) return;
  if (r.resumed)
    say(stdout, "thicken run: restart from %s at strain %.6g (step %lld) -> strain %g, appending to %s.h5\n",
        r.resumed->path.c_str(), s.box.strain, static_cast<long long>(s.step), p.strain, p.output.c_str());
  else
    say(stdout, "thicken run: N = %d, phi = %.4f, %s = %g%s, mu_s = %g%s, mu_r = %s, strain %g -> %s.h5\n", N,
        phi_now, p.control == Control::stress ? "stress" : "shear_rate",
        p.control == Control::stress ? p.stress : p.shear_rate,
        p.control == Control::stress ? " sigma0 (sigma0 = F0/(6 pi a_s))" : " /t0", p.mu_s,
        p.mu_s_texture == Texture::sin4 ? " (sin4 texture)" : "",
        p.mu_r_texture == Texture::sin4
            ? ("sin4 texture, " + std::string(to_string(p.friction_rule)) + " rule").c_str()
            : format_number(p.mu_r).c_str(),
        p.strain, p.output.c_str());
  say(stdout, "  solver: %s\n", solver.description().c_str());
  const int size = world_rank_count();
  if (size > 1)
    say(stdout, "  %d ranks: %s, %.0f%% above the mean particle count at most, %d ghosts on rank 0\n", size,
        domain.uses_cells() ? "METIS partition of cells one pair reach wide" : "slabs along y",
        100 * (imbalance - 1), s.particles.ghosts);
}

// The fraction of -strain of the next progress line; progress is a fraction of -strain, so a
// restart that changes it starts the count afresh.
double next_progress(const RunRequest& r, const RunBookkeeping& book, double strain) {
  if (r.resumed && r.p.strain != r.resumed->checkpoint.params.strain)
    return next_multiple(strain / r.p.strain, r.p.progress_every);
  return book.next_progress;
}

// The run file is flushed first, so that it holds at least the rows the checkpoint counts.
// A checkpoint that cannot be written stops the run as an output fault (exit 74; the previous
// checkpoint is kept): HDF5 may crash closing the failed file at MPI_Finalize.
void write_run_checkpoint(RunOutput& output, const std::string& name, const Checkpoint& c) {
  output.flush();
  if (!is_root()) return;
  try {
    write_checkpoint(name, c);
  } catch (const CheckpointError& err) {
    throw RunFileError(err.what());  // to RunFileOutput::fault, as a run file that cannot be written
  }
}

// The run's log, open from the lock on until the run returns or throws (command_run below).
std::optional<RunLogFile> log_file;

int run_simulation() {
  const RunRequest r = read_run_request();
  const Params& p = r.p;
  PetscResistanceSolver solver(PETSC_COMM_WORLD, p.pc_lag, p.pc_lag_factor_cost);  // reads -ksp_*/-pc_*
  if (help_requested()) return 0;
  std::unique_ptr<RunLock> lock = take_lock(r);
  if (is_root()) log_file.emplace(p.output, r.resumed.has_value());
  install_stop_handlers(p.output, lock ? lock->path() : "");
  SpatialDomain domain(PETSC_COMM_WORLD, p);
  State s(p);
  Dynamics dyn(p, solver, domain);
  const RunBookkeeping book = start_state(r, s, dyn, solver, domain);
  Runner runner(p, s, dyn, domain);
  // The first solve reads the remaining solver options (-mat_type, -mat_mumps_*): only then can
  // unknown options be told apart, and only then is the run file created or reopened.
  runner.evaluate_first();
  reject_unused_options();
  RunFileOutput output(p, std::move(lock), open_run_file(r, book), s, domain);
  print_start(r, s, output.particles(), domain, solver);

  const bool root = is_root();
  TimeSeriesRecorder series(output, p.timeseries_every, root);
  SnapshotWriter snapshots(output, p.snapshot_every, book.next_snapshot);
  SteadyState steady(p.steady_from, book, root);
  StopSignalWatcher signals(checkpoint_path(p.output));
  JamWatch jam(p, book.jam_slow_steps);
  ProgressReporter progress(p.strain, p.progress_every, next_progress(r, book, s.box.strain), root, wall_seconds);
  CheckpointPolicy checkpoints(
      p, s.box.strain, root,
      [&] { return capture_checkpoint(p, output.run_id(), s, dyn, solver, domain, runner.bookkeeping()); },
      [&](const Checkpoint& c) { write_run_checkpoint(output, p.output, c); }, wall_seconds);
  // A stop signal outranks jamming; the reports come in this order.
  for (RunObserver* o : std::initializer_list<RunObserver*>{&series, &snapshots, &signals, &jam, &progress,
                                                            &steady, &checkpoints})
    runner.add(*o);
  try {
    const RunEnd end = runner.run();
    output.record_end(end.stop);
    runner.report(end);
    return end.stop.status;
  } catch (const RunFileError& err) {
    output.fault(err);
  }
}

}  // namespace

// The simulation; an error that ends it is also the last line of its log.
int command_run() {
  try {
    const int status = run_simulation();
    log_file.reset();
    return status;
  } catch (const std::exception& e) {
    log_line(std::string("thicken: error: ") + e.what());
    log_file.reset();
    throw;
  }
}

}  // namespace thicken
