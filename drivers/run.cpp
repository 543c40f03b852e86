// `thicken run`: the time loop with output, progress, jamming, fault handling, checkpoints,
// restart and the stop signals.
#include "commands.hpp"
#include "thicken/checkpoint.hpp"
#include "thicken/invocation.hpp"
#include "thicken/jamming.hpp"
#include "thicken/observables.hpp"
#include "thicken/options.hpp"
#include "thicken/packing.hpp"
#include "thicken/petsc_solver.hpp"
#include "thicken/run_lock.hpp"
#include "thicken/spatial_domain.hpp"
#include "thicken/stages.hpp"
#include <petscsys.h>
#include <cmath>
#include <cstdarg>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <optional>
#include <sstream>
#include <sys/stat.h>
#include <unistd.h>

namespace thicken {

namespace {

// Names the first fault of an evaluation on this rank, or returns "": a non-finite quantity,
// or a runaway contact overlap (δ_n beyond overlap_max h_r, the largest one here is named).
// Contacts are looked at on the rank that counts their pair (domain.hpp).
std::string non_finite(const State& s, const Evaluation& e, const Params& p) {
  if (!std::isfinite(e.rate)) return "non-finite shear rate";
  for (int i = 0; i < s.particles.owned(); ++i) {
    if (!s.particles.U[i].allFinite() || !std::isfinite(s.particles.W[i])) {
      std::ostringstream m;
      m << "non-finite velocity of particle " << s.particles.id[i];
      return m.str();
    }
  }
  double largest = p.overlap_max * p.h_r;
  const ContactRecord* worst = nullptr;
  for (const ContactRecord& r : e.forces.contacts) {
    const double delta = std::isnan(r.delta) ? HUGE_VAL : r.delta;
    if (delta > largest && counted_here(s.particles, s.pairs.pairs()[r.pair])) {
      largest = delta;
      worst = &r;
    }
  }
  if (!worst) return "";
  const Pair& q = s.pairs.pairs()[worst->pair];
  std::ostringstream m;
  m << "runaway overlap of particles " << s.particles.id[q.i] << " and " << s.particles.id[q.j]
    << ": delta_n/h_r = " << worst->delta / p.h_r << " > -overlap_max " << p.overlap_max;
  return m.str();
}

// The message of the lowest rank that has one, on every rank ("" if none has).
std::string first_message(const std::string& mine) {
  int rank = 0, size = 1;
  MPI_Comm_rank(PETSC_COMM_WORLD, &rank);
  MPI_Comm_size(PETSC_COMM_WORLD, &size);
  int from = mine.empty() ? size : rank;
  MPI_Allreduce(MPI_IN_PLACE, &from, 1, MPI_INT, MPI_MIN, PETSC_COMM_WORLD);
  return from == size ? "" : broadcast_text(mine, from);
}

double row_value(const Row& row, const char* name) {
  for (const auto& [k, v] : row)
    if (std::string(k) == name) return v;
  return 0;
}

std::string format_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// <output>.log beside the run file: what the run prints on rank 0 (a restart appends to it).
FILE* run_log = nullptr;

// Whether standard output or error already goes to `path` (thicken run -output x > x.log,
// or a campaign's log): the log then needs no second writer.
bool terminal_goes_to(const std::string& path) {
  struct stat file, out;
  if (stat(path.c_str(), &file) != 0) return false;
  for (int fd : {STDOUT_FILENO, STDERR_FILENO})
    if (fstat(fd, &out) == 0 && out.st_dev == file.st_dev && out.st_ino == file.st_ino) return true;
  return false;
}

struct RunLogFile {
  RunLogFile(const std::string& output, bool append) {
    if (terminal_goes_to(output + ".log")) return;
    run_log = std::fopen((output + ".log").c_str(), append ? "a" : "w");
    if (run_log) std::fprintf(run_log, "$ %s\n", invocation_text().c_str());
  }
  ~RunLogFile() {
    if (run_log) std::fclose(run_log);
    run_log = nullptr;
  }
};

// printf to `stream` and to the run's log.
[[gnu::format(printf, 2, 3)]] void say(FILE* stream, const char* format, ...) {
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

volatile std::sig_atomic_t stop_signal = 0;
// What a second SIGINT needs, set before the handlers are installed: the lock to remove and
// the checkpoint to name (plain C strings: a signal handler may use only async-signal-safe calls).
char lock_file[4096] = "", restart_hint[4200] = "";

void write_stderr(const char* text) {
  std::size_t n = 0;
  while (text[n]) ++n;
  if (write(STDERR_FILENO, text, n) < 0) return;
}

void on_stop_signal(int sig) {
  if (sig == SIGINT && stop_signal == SIGINT) {
    // A second Ctrl-C: stop now. The last checkpoint (written by rename, never partial) is
    // the restartable state; the lock goes so that the restart is not refused.
    write_stderr("\nthicken: second SIGINT: stopped at once (exit status 130); ");
    write_stderr(restart_hint);
    if (*lock_file) unlink(lock_file);
    _exit(kExitUserInterrupt);
  }
  stop_signal = sig;
  if (sig == SIGINT)
    write_stderr("\nthicken: SIGINT: finishing the step and writing a checkpoint (Ctrl-C again stops at once)\n");
}

// SIGTERM and SIGUSR1 (what SLURM sends before the time limit) and SIGINT (Ctrl-C) ask the run
// to stop after the current step with a checkpoint. Installed after PetscInitialize: they
// replace PETSc's.
void install_stop_handlers(const std::string& output, const std::string& lock) {
  std::snprintf(lock_file, sizeof lock_file, "%s", lock.c_str());
  std::snprintf(restart_hint, sizeof restart_hint,
                "continue from the last checkpoint, if any: thicken run -restart %s\n", checkpoint_path(output).c_str());
  struct sigaction sa = {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  for (int sig : {SIGTERM, SIGUSR1, SIGINT}) sigaction(sig, &sa, nullptr);
  // Beyond a file-size limit (ulimit -f) a write then fails with EFBIG and is reported like a
  // full disk, instead of SIGXFSZ ending the process without a word.
  std::signal(SIGXFSZ, SIG_IGN);
}

const char* signal_name(int sig) { return sig == SIGTERM ? "SIGTERM" : sig == SIGINT ? "SIGINT" : "SIGUSR1"; }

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

// Within this many -dstrain_max of -strain, the state before each step is kept: one of them is
// the state before the last step (a step's strain is at most dstrain_max at its start rate;
// the margin covers a rate that grows within the step).
constexpr double kLastStepsStrain = 4;

// The ETA of the progress lines, from the pace measured since the run's kWarmupSteps-th step:
// the first steps (first factorisations, pair searches, warm-up of the adaptive lag) are not
// representative of the rest.
class Pace {
 public:
  static constexpr std::int64_t kWarmupSteps = 200;
  void record(std::int64_t steps, double strain, double wall) {
    if (steps == kWarmupSteps) strain_ = strain, wall_ = wall;
  }
  std::string eta_text(std::int64_t steps, double strain, double wall, double target) const {
    if (steps <= kWarmupSteps || !(strain > strain_)) return "after " + std::to_string(kWarmupSteps) + " steps";
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.0f s", (wall - wall_) / (strain - strain_) * std::max(0.0, target - strain));
    return buf;
  }

 private:
  double strain_ = 0, wall_ = 0;
};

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

// The first multiple of `every` above x.
double next_multiple(double x, double every) { return (std::floor(x / every) + 1) * every; }

// The run's log, open from the lock on until the run returns or throws (command_run below).
std::optional<RunLogFile> log_file;

int run_simulation();

}  // namespace

// The simulation; an error that ends it is also the last line of its log.
int command_run() {
  try {
    const int status = run_simulation();
    log_file.reset();
    return status;
  } catch (const std::exception& e) {
    if (run_log) std::fprintf(run_log, "thicken: error: %s\n", e.what());
    log_file.reset();
    throw;
  }
}

namespace {

int run_simulation() {
  // -restart is read first: the checkpoint supplies the defaults of every other option.
  const std::string restart = string_option("-restart");
  std::optional<CheckpointRead> resumed;
  if (!restart.empty()) {
    resumed = restart_checkpoint(restart);
    if (!resumed->warning.empty() && is_root())
      std::fprintf(stderr, "thicken: warning: %s\n", resumed->warning.c_str());
  }
  const Params p = resumed ? restart_params(resumed->checkpoint, restart) : read_params();
  PetscResistanceSolver solver(PETSC_COMM_WORLD, p.pc_lag, p.pc_lag_factor_cost);  // reads -ksp_*/-pc_*
  if (help_requested()) return 0;
  const int size = world_rank_count();
  const std::string run_path = p.output + ".h5";
  std::unique_ptr<RunLock> lock;  // rank 0 holds it until the run returns, by success or by error
  on_root([&] {
    check_output_directory(p.output);
    lock = std::make_unique<RunLock>(p.output);
    if (!resumed && !p.force && file_exists(run_path)) {
      // Said before any work; RunFile refuses too.
      std::string hint;
      if (file_exists(checkpoint_path(p.output)) || file_exists(previous_checkpoint_path(p.output)))
        hint = ", or continue that run with -restart " + checkpoint_path(p.output);
      throw RunFileError("'" + run_path + "' exists; refusing to overwrite it (give -force to replace it, "
                         "or another -output" + hint + ")");
    }
  });
  if (is_root()) log_file.emplace(p.output, resumed.has_value());
  install_stop_handlers(p.output, lock ? lock->path() : "");

  const bool root = is_root();
  // Every rank holds the whole initial configuration (or checkpoint) and keeps its slab.
  SpatialDomain domain(PETSC_COMM_WORLD, p);
  State s(p);
  Dynamics dyn(p, solver, domain);
  RunBookkeeping book;
  if (resumed) {
    restore_checkpoint(resumed->checkpoint, s, dyn, solver, domain);
    book = resumed->checkpoint.run;
  } else {
    const Configuration c = initial_configuration(p);
    State whole(p);
    whole.box = c.box;
    whole.particles = c.particles;
    domain.distribute(whole, s);
  }
  const int N = static_cast<int>(domain.sum(s.particles.owned()));


  // The first solve reads the remaining solver options (-mat_type, -mat_mumps_*): only then
  // can unknown options be told apart, and only then is the run file created or reopened.
  // A failed first solve is a numerical fault like any later one: it is raised in the loop
  // below, once the run file exists to record it.
  const Evaluation* e = nullptr;
  std::optional<SolveError> first_fault;
  try {
    e = &dyn.begin_step(s);
  } catch (const SolveError& err) {
    first_fault = err;
  }
  reject_unused_options();
  // The run file exists on rank 0 only; `out` is a null sink elsewhere.
  std::unique_ptr<RunFile> file;
  on_root([&] {
    if (resumed) {
      const Checkpoint& ck = resumed->checkpoint;
      file = std::make_unique<RunFile>(run_path, RunFileAppend{book.timeseries_rows, book.snapshots, ck.run_id});
    } else {
      file = std::make_unique<RunFile>(run_path, p.force);
      // Checkpoints of that name belong to a run this file replaces: a restart must not find them.
      for (const std::string& old : {checkpoint_path(p.output), previous_checkpoint_path(p.output),
                                     checkpoint_path(p.output) + ".tmp"})
        std::remove(old.c_str());
    }
    file->write_parameters(p, size);
  });
  RunFile* out = file.get();
  // Snapshots: on several ranks written collectively with parallel HDF5, each rank its own
  // particles at the rows of their ids (ids 0 … N−1, as packings, text input and checkpoints
  // give them); otherwise gathered to rank 0 in id order. Collective either way.
  double id_max = -1;
  for (int i = 0; i < s.particles.owned(); ++i) id_max = std::max(id_max, double(s.particles.id[i]));
  const bool parallel_snapshots = size > 1 && domain.max(id_max) == N - 1;
  GatheredState gathered(p);
  Evaluation gathered_evaluation;  // the gathered rate and contact records, as write_snapshot takes them
  auto write_snapshot = [&](const Evaluation* ev) {
    if (!parallel_snapshots) {
      domain.gather(s, ev ? &ev->forces.contacts : nullptr, ev ? ev->rate : 0.0, {}, gathered);
      gathered_evaluation.rate = gathered.rate;
      gathered_evaluation.forces.contacts.swap(gathered.contacts);
      on_root([&] { out->write_snapshot(gathered.state, ev ? &gathered_evaluation : nullptr); });
      return;
    }
    int k = root ? out->snapshots() : 0;
    MPI_Bcast(&k, 1, MPI_INT, 0, PETSC_COMM_WORLD);
    on_root([&] { out->suspend(); });
    const long contacts = write_snapshot_collective(run_path, k, PETSC_COMM_WORLD, s, ev);
    on_root([&] {
      out->resume();
      XdmfSnapshot entry = xdmf_entry(s, contacts);
      entry.n = N;
      out->record_snapshot(entry);
    });
  };
  double covered = 0;
  for (int i = 0; i < s.particles.owned(); ++i) covered += kPi * s.particles.radius[i] * s.particles.radius[i];
  const double phi_now = domain.sum(covered) / s.box.area();
  if (root && resumed)
    say(stdout, "thicken run: restart from %s at strain %.6g (step %lld) -> strain %g, appending to %s\n",
                resumed->path.c_str(), s.box.strain, static_cast<long long>(s.step), p.strain,
                run_path.c_str());
  else if (root)
    say(stdout, "thicken run: N = %d, phi = %.4f, %s = %g%s, mu_s = %g%s, mu_r = %s, strain %g -> %s.h5\n",
                N, phi_now,
                p.control == Control::stress ? "stress" : "shear_rate",
                p.control == Control::stress ? p.stress : p.shear_rate,
                p.control == Control::stress ? " sigma0 (sigma0 = F0/(6 pi a_s))" : " /t0", p.mu_s,
                p.mu_s_texture == Texture::sin4 ? " (sin4 texture)" : "",
                p.mu_r_texture == Texture::sin4
                    ? ("sin4 texture, " + std::string(to_string(p.friction_rule)) + " rule").c_str()
                    : format_number(p.mu_r).c_str(),
                p.strain, p.output.c_str());
  if (root) say(stdout, "  solver: %s\n", solver.description().c_str());
  const double imbalance = domain.imbalance(s.particles);  // collective
  if (root && size > 1)
    say(stdout, "  %d ranks: %s, %.0f%% above the mean particle count at most, %d ghosts on rank 0\n", size,
                domain.uses_cells() ? "METIS partition of cells one pair reach wide" : "slabs along y",
                100 * (imbalance - 1), s.particles.ghosts);

  JamDetector jam(jam_rate(p), p.jam_steps);
  jam.restore(book.jam_slow_steps);
  double next_snapshot = book.next_snapshot, next_progress = book.next_progress;
  if (resumed && p.strain != resumed->checkpoint.params.strain)  // progress is a fraction of -strain
    next_progress = next_multiple(s.box.strain / p.strain, p.progress_every);
  double strain_sum_rate = book.strain_sum_rate, time_steady = book.time_steady,
         stress_sum = book.stress_sum;  // ∫γ̇ dt, ∫dt, ∫σ_xy dt
  const double t_start = wall_seconds();
  double last_flush = t_start, last_checkpoint = t_start;
  double next_checkpoint = p.checkpoint_every_strain > 0
                               ? next_multiple(s.box.strain, p.checkpoint_every_strain) : HUGE_VAL;
  std::string state = "completed", message;
  int status = 0;
  std::int64_t steps = 0;

  // The state between finish_step and the next begin_step, with the bookkeeping that goes
  // with it. Writing it never changes the trajectory.
  auto capture = [&] {
    const RunBookkeeping b{next_snapshot, next_progress, strain_sum_rate, time_steady, stress_sum,
                           jam.slow_steps(), out ? out->rows() : 0, out ? out->snapshots() : 0};
    return capture_checkpoint(p, out ? out->run_id() : "", s, dyn, solver, domain, b);
  };
  // The run file is flushed first, so that it holds at least the rows the checkpoint counts.
  // A checkpoint that cannot be written stops the run as an output fault (exit 74, below; the
  // previous checkpoint is kept): HDF5 may crash closing the failed file at MPI_Finalize.
  auto commit = [&](const Checkpoint& c) {
    StageScope io(Stage::io);
    last_flush = last_checkpoint = wall_seconds();
    if (p.checkpoint_every_strain > 0) next_checkpoint = next_multiple(s.box.strain, p.checkpoint_every_strain);
    if (root) {
      out->flush();
      try {
        write_checkpoint(p.output, c);
      } catch (const CheckpointError& err) {
        throw RunFileError(err.what());  // to output_fault, as a run file that cannot be written
      }
    }
  };
  // The final snapshot and state go to the run file before the final checkpoint: a run killed
  // in between is complete on disk, or continues from the previous checkpoint and ends the same.
  bool finished = false;
  auto finish_run_file = [&] {
    write_snapshot(e);  // the final state with its velocities
    if (root) {
      out->set_state(state, message);
      out->flush();
    }
    finished = true;
  };
  // Rank 0 could not write the run file or a checkpoint (disk full, file-size limit). The
  // other ranks wait in a collective, and HDF5 1.10 crashes when it closes such a file at
  // MPI_Finalize: say so, release the lock and end every rank now.
  auto output_fault = [&](const RunFileError& err) {
    say(stderr, "thicken: error: %s; run stopped at strain %g (step %lld), exit status %d: %s\n",
                 err.what(), s.box.strain, static_cast<long long>(s.step), kExitOutput,
                 file_exists(checkpoint_path(p.output))
                     ? ("continue with -restart " + checkpoint_path(p.output) + " once the output can be written").c_str()
                     : "no checkpoint was written yet");
    std::fflush(stdout);
    std::fflush(stderr);
    if (lock) lock.reset();
    else RunLock::release(p.output);  // rank 0, the holder, is ended by MPI_Abort below
    if (size == 1) std::_Exit(kExitOutput);
    MPI_Abort(PETSC_COMM_WORLD, kExitOutput);
  };
  auto guarded = [&](const std::function<void()>& io) {
    try {
      io();
    } catch (const RunFileError& err) {
      output_fault(err);
    }
  };
  // The final state is a row of the time series too (no step starts from it: dt 0).
  auto append_final_row = [&] {
    Row row = timeseries_row(s, *e, 0.0, p.h_r, 0.0, domain);
    for (auto& [k, v] : row)
      if (std::string(k) == "dt" || std::string(k) == "wall_time" || std::string(k) == "step_rejections") v = 0;
    if (root) out->append_row(row);
  };
  std::optional<Checkpoint> before_last;  // the whole state on rank 0 only (capture_checkpoint)
  double before_last_strain = NAN;
  Pace pace;
  auto check_finite = [&] {
    if (const std::string bad = first_message(non_finite(s, *e, p)); !bad.empty())
      throw SolveError(bad + " at step " + std::to_string(s.step));
  };

  try {
    if (first_fault) throw *first_fault;
    check_finite();
    while (s.box.strain < p.strain) {
      const double t0 = wall_seconds();
      if (s.box.strain >= next_snapshot) {
        StageScope io(Stage::io);
        write_snapshot(e);
        next_snapshot += p.snapshot_every;
      }
      Row row = timeseries_row(s, *e, 0.0, p.h_r, 0.0, domain);
      const double rate = e->rate, eta = relative_viscosity(e->stress.total_xy(), e->rate);
      const int contacts = static_cast<int>(row_value(row, "contacts"));
      const double strain_before = s.box.strain;
      const double dt = dyn.finish_step(s, p.strain);  // the last step ends on -strain
      const double step_rate = (s.box.strain - strain_before) / dt;  // the rate strain advanced at
      ++steps;
      for (auto& [k, v] : row) {
        if (std::string(k) == "dt") v = dt;
        if (std::string(k) == "wall_time") v = wall_seconds() - t0;
        if (std::string(k) == "step_rejections") v = dyn.rejections();
        if (std::string(k) == "dt_rule") v = static_cast<double>(dyn.step_rule());
      }
      if (root && s.step % p.timeseries_every == 0) {
        StageScope io(Stage::io);
        out->append_row(row);
        // Flush now and then so that a killed job leaves a readable file.
        if (wall_seconds() - last_flush > 30) {
          out->flush();
          lock->refresh();
          last_flush = wall_seconds();
        }
      }
      if (s.box.strain >= p.steady_from) {
        time_steady += dt;
        strain_sum_rate += step_rate * dt;
        stress_sum += row_value(row, "stress_xy") * dt;
      }
      const bool jammed = p.control == Control::stress && jam.update(step_rate);
      if (jammed) {
        state = "jammed";
        std::ostringstream m;
        m << "|shear rate| < stress/jam_viscosity = " << jam_rate(p) << " (eta_r > " << p.jam_viscosity
          << ") for " << p.jam_steps << " steps at strain " << s.box.strain;
        message = m.str();
      }
      pace.record(steps, s.box.strain, wall_seconds());
      if (root && s.box.strain >= next_progress * p.strain) {
        say(stdout, "  strain %7.4f  rate %10.4g  eta_r %10.4g  contacts %5d  %7.1f steps/s  ETA %s\n",
                    s.box.strain, rate, eta, contacts, steps / (wall_seconds() - t_start),
                    pace.eta_text(steps, s.box.strain, wall_seconds(), p.strain).c_str());
        std::fflush(stdout);
        next_progress += p.progress_every;
      }
      // Every rank must take the same decision: the signal of any rank, rank 0's clock.
      int stop[2] = {stop_signal, root && p.checkpoint_every_minutes > 0 &&
                                      wall_seconds() - last_checkpoint >= 60 * p.checkpoint_every_minutes};
      if (size > 1) MPI_Allreduce(MPI_IN_PLACE, stop, 2, MPI_INT, MPI_MAX, PETSC_COMM_WORLD);
      const int signal = stop[0];
      const bool landed = s.box.strain >= p.strain;
      const bool due = jammed || signal || landed || s.box.strain >= next_checkpoint || stop[1];
      std::optional<Checkpoint> pending;
      if (due) pending = capture();
      // The state before the last (shortened) step becomes the previous checkpoint, the final
      // state the last: a larger -strain continues from the former (restart_checkpoint).
      if (landed && before_last && before_last_strain == strain_before) commit(*before_last);
      if (!landed && s.box.strain + kLastStepsStrain * p.dstrain_max >= p.strain)
        before_last = pending ? *pending : capture(), before_last_strain = s.box.strain;
      if (signal) {
        state = "interrupted";
        message = std::string(signal_name(signal)) + " at strain " + format_number(s.box.strain) +
                  ": continue with: thicken run -restart " + checkpoint_path(p.output);
        commit(*pending);
        status = signal == SIGINT ? kExitUserInterrupt : kExitInterrupted;
        break;
      }
      if (jammed) {
        finish_run_file();
        commit(*pending);
        break;
      }
      e = &dyn.begin_step(s);
      check_finite();
      if (landed) {
        append_final_row();
        finish_run_file();
      }
      // Only a state whose next evaluation succeeded is checkpointed: a fault keeps the last
      // good checkpoint.
      if (pending) commit(*pending);
    }
    if (!finished && (state == "completed" || state == "jammed")) finish_run_file();
  } catch (const SolveError& err) {
    state = "failed";
    message = err.what();
    status = kExitFault;
    guarded([&] { write_snapshot(nullptr); });  // the last configuration reached
  } catch (const RunFileError& err) {
    output_fault(err);
  }
  guarded([&] {
    if (root) {
      out->set_state(state, message);
      out->flush();
    }
  });

  const double wall = wall_seconds() - t_start;
  if (root) {
    if (state == "jammed") say(stdout, "JAMMED: %s\n", message.c_str());
    if (state == "failed") say(stderr, "thicken: run stopped: %s\n", message.c_str());
    if (state == "interrupted")
      say(stderr, "thicken: interrupted by %s (exit status %d)\n", message.c_str(), status);
    say(stdout, "done: %lld steps, strain %.4f, wall %.1f s (%.3g ms/step, %.0f steps/strain)\n",
                static_cast<long long>(steps), s.box.strain, wall, 1e3 * wall / std::max<std::int64_t>(steps, 1),
                s.box.strain > 0 ? steps / s.box.strain : 0.0);
    if (time_steady == 0 && (state == "completed" || state == "jammed"))
      say(stdout, "no steady state sampled: the run ended at strain %.4g, below -steady_from %g where the "
                  "averages start (give a larger -strain, or a smaller -steady_from)\n", s.box.strain, p.steady_from);
    if (time_steady > 0 && state != "interrupted")
      // ⟨γ̇⟩ = strain/time over the window; η_r = ⟨σ_xy⟩/(η0 ℓ_z ⟨γ̇⟩) = ⟨σ̃⟩/⟨γ̇̃⟩.
      say(stdout, "steady state (strain >= %g): <shear_rate> = %.5g, eta_r = %.5g\n", p.steady_from,
                  strain_sum_rate / time_steady,
                  relative_viscosity(stress_sum / time_steady, strain_sum_rate / time_steady));
  }
  return status;
}

}  // namespace
}  // namespace thicken
