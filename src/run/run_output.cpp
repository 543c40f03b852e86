#include "thicken/run_output.hpp"
#include "thicken/exit_status.hpp"
#include "thicken/ranks.hpp"
#include "thicken/run_log.hpp"
#include "thicken/checkpoint.hpp"
#include "thicken/stages.hpp"
#include <petscsys.h>
#include <algorithm>
#include <cstdlib>
#include <sys/stat.h>

namespace thicken {

RunFileOutput::RunFileOutput(const Params& p, std::unique_ptr<RunLock> lock, std::unique_ptr<RunFile> file,
                             const State& s, SpatialDomain& domain)
    : p_(p), s_(s), domain_(domain), lock_(std::move(lock)), file_(std::move(file)), gathered_(p),
      last_flush_(wall_seconds()) {
  MPI_Comm_size(PETSC_COMM_WORLD, &ranks_);
  N_ = static_cast<int>(domain.sum(s.particles.owned()));
  double id_max = -1;
  for (int i = 0; i < s.particles.owned(); ++i) id_max = std::max(id_max, double(s.particles.id[i]));
  parallel_snapshots_ = ranks_ > 1 && domain.max(id_max) == N_ - 1;
}

void RunFileOutput::append_row(const Row& row) {
  if (file_) file_->append_row(row);
}

void RunFileOutput::flush() {
  if (file_) file_->flush();
  last_flush_ = wall_seconds();
}

void RunFileOutput::flush_now_and_then() {
  if (wall_seconds() - last_flush_ <= kFlushSeconds) return;
  if (file_) file_->flush();
  if (lock_) lock_->refresh();
  last_flush_ = wall_seconds();
}

void RunFileOutput::write_snapshot(const Evaluation* e) {
  if (!parallel_snapshots_) {
    domain_.gather(s_, e ? &e->forces.contacts : nullptr, e ? e->rate : 0.0, {}, gathered_);
    // The gathered rate and contact records, as write_snapshot takes them.
    gathered_evaluation_.rate = gathered_.rate;
    gathered_evaluation_.forces.contacts.swap(gathered_.contacts);
    on_root([&] { file_->write_snapshot(gathered_.state, e ? &gathered_evaluation_ : nullptr); });
    return;
  }
  int k = file_ ? file_->snapshots() : 0;
  MPI_Bcast(&k, 1, MPI_INT, 0, PETSC_COMM_WORLD);
  on_root([&] { file_->suspend(); });
  const long contacts = write_snapshot_collective(p_.output + ".h5", k, PETSC_COMM_WORLD, s_, e);
  on_root([&] {
    file_->resume();
    XdmfSnapshot entry = xdmf_entry(s_, contacts);
    entry.n = N_;
    file_->record_snapshot(entry);
  });
}

void RunFileOutput::record_end(const StopRequest& end) {
  if (!file_) return;
  file_->set_state(end.state, end.message);
  file_->flush();
}

void RunFileOutput::fault(const RunFileError& err) {
  struct stat st;
  const std::string checkpoint = checkpoint_path(p_.output);
  say(stderr, "thicken: error: %s; run stopped at strain %g (step %lld), exit status %d: %s\n",
      err.what(), s_.box.strain, static_cast<long long>(s_.step), kExitOutput,
      stat(checkpoint.c_str(), &st) == 0
          ? ("continue with -restart " + checkpoint + " once the output can be written").c_str()
          : "no checkpoint was written yet");
  std::fflush(stdout);
  std::fflush(stderr);
  if (lock_) lock_.reset();
  else RunLock::release(p_.output);  // rank 0, the holder, is ended by MPI_Abort below
  if (ranks_ == 1) std::_Exit(kExitOutput);
  MPI_Abort(PETSC_COMM_WORLD, kExitOutput);
  std::_Exit(kExitOutput);
}

}  // namespace thicken
