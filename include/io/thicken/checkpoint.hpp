// The checkpoint <output>.chk.h5 (docs/file-format.md, "Checkpoint"): everything a run needs
// to continue bit for bit on the same rank count. Particles are stored by global id and the
// pair list by (id_i, id_j), so that another rank count can read the state later.
// Owns the layout, the atomic write (temporary file, fsync, rename, previous one kept) and
// the verified read (checksum trailer, completeness marker, checksum) with its fallback to
// the previous file.
// It captures and restores the state of the modules but does not decide when to write.
#pragma once
#include "thicken/dynamics.hpp"
#include "thicken/petsc_solver.hpp"
#include "thicken/runfile.hpp"
#include "thicken/spatial_domain.hpp"
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace thicken {

struct CheckpointError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// The run loop's bookkeeping at the checkpoint.
struct RunBookkeeping {
  double next_snapshot = 0;   // strain of the next snapshot
  double next_progress = 0;   // fraction of -strain of the next progress line
  double strain_sum_rate = 0, time_steady = 0, stress_sum = 0;  // ∫γ̇ dt, ∫dt, ∫σ_xy dt (steady)
  int jam_slow_steps = 0;     // consecutive slow steps counted by the jam detector
  std::int64_t timeseries_rows = 0;  // rows of /timeseries written
  int snapshots = 0;          // /snapshots/<k> written

  // The checkpoint's /run section through io; R is RunBookkeeping or const RunBookkeeping.
  template <class Io, class R>
  static void checkpoint_section(Io& io, R& r) {
    io.group("run");
    io.number("next_snapshot", r.next_snapshot);
    io.number("next_progress", r.next_progress);
    io.number("strain_sum_rate", r.strain_sum_rate);
    io.number("time_steady", r.time_steady);
    io.number("stress_sum", r.stress_sum);
    io.integer("jam_slow_steps", r.jam_slow_steps);
    io.integer("timeseries_rows", r.timeseries_rows);
    io.integer("snapshots", r.snapshots);
  }
};

// The pair list by global ids, one entry per pair. The list order is kept: it fixes the
// order of every sum over pairs, and so the last bits of the continuation.
struct SavedPairs {
  std::vector<std::int64_t> id_i, id_j;
  std::vector<std::int64_t> contact;  // 1: the pair carries springs
  std::vector<Vec2> xi_t, xi_r;
};

struct Checkpoint {
  Params params;
  int ranks = 1;
  std::string run_id;          // of the run file it belongs to
  Box box;                     // L_x, L_y, strain
  double time = 0;
  std::int64_t step = 0;
  Particles particles;         // id, position, radius, ψ, last Ũ and W̃ (in id order)
  std::vector<std::int64_t> owner;  // rank owning each particle when written
  std::vector<double> partition;  // SpatialDomain::partition(): slab cuts or cell owners
  SavedPairs pairs;
  std::vector<Vec2> moved;     // pair-list displacements since its build, per particle
  double strain_at_build = 0;
  int rebuilds = 0;
  DynamicsMemory dynamics;     // 3 per particle, in id order
  SolverLag solver;            // the rows of every rank, from global row 0
  RunBookkeeping run;
};

// The state between Dynamics::finish_step and the next begin_step, gathered from every rank
// of the domain (collective): complete on rank 0, empty elsewhere.
Checkpoint capture_checkpoint(const Params& p, const std::string& run_id, const State& s,
                              const Dynamics& dyn, const PetscResistanceSolver& solver,
                              const SpatialDomain& domain, const RunBookkeeping& run);
// Puts a checkpoint (read on every rank) back into a State made for its parameters, the
// Dynamics, the solver and the domain; on the rank count it was written with, the next
// begin_step continues bit for bit as the original run did, on another one to round-off
// (the particles are redistributed and the preconditioner is refactorised).
void restore_checkpoint(const Checkpoint& c, State& s, Dynamics& dyn, PetscResistanceSolver& solver,
                        SpatialDomain& domain);

std::string checkpoint_path(const std::string& output);           // <output>.chk.h5
std::string previous_checkpoint_path(const std::string& output);  // <output>.chk.prev.h5
// <output> of a checkpoint path (<output>.chk.h5 or <output>.chk.prev.h5); throws otherwise.
std::string output_of_checkpoint(const std::string& path);

// Writes <output>.chk.h5.tmp, fsyncs it, keeps the current checkpoint as .chk.prev.h5 and
// renames the temporary to <output>.chk.h5.
void write_checkpoint(const std::string& output, const Checkpoint& c);
// Reads one file, verifying its checksum trailer (before HDF5 parses the file), completeness
// marker, format and checksum.
Checkpoint read_checkpoint_file(const std::string& path);
// Appends the trailer over the file's bytes, write_checkpoint's last step. Tests use it on a
// checkpoint changed with HDF5 (which drops the trailer) to reach the checks behind it.
void append_checksum_trailer(const std::string& path);

struct CheckpointRead {
  Checkpoint checkpoint;
  std::string path;     // the file used
  std::string warning;  // non-empty when the newest was unusable and the previous one is used
};
// Reads <output>.chk.h5, or, when it is missing, incomplete or corrupt, <output>.chk.prev.h5
// with a warning saying why. Throws CheckpointError when neither is usable.
CheckpointRead read_checkpoint(const std::string& path);

}  // namespace thicken
