// The run file as the observers write to it (RunOutput), and its implementation for
// `thicken run` (RunFileOutput): the file on rank 0 with its lock and flushes, the snapshots
// written collectively or gathered, and the output fault that ends the run.
#pragma once
#include "thicken/observer.hpp"
#include "thicken/run_lock.hpp"
#include "thicken/runfile.hpp"
#include "thicken/spatial_domain.hpp"
#include <cstdint>
#include <memory>

namespace thicken {

class RunOutput {
 public:
  virtual ~RunOutput() = default;
  virtual void append_row(const Row& row) = 0;
  virtual void flush() = 0;
  // Flushes when the last flush is older than kFlushSeconds, so that a killed job leaves a
  // readable file.
  virtual void flush_now_and_then() = 0;
  // /snapshots/<k> of the current state with its evaluation (none: null); collective.
  virtual void write_snapshot(const Evaluation* e) = 0;
  // The /state attribute and its message, flushed.
  virtual void record_end(const StopRequest& end) = 0;
  virtual std::int64_t rows() const = 0;
  virtual int snapshots() const = 0;
  static constexpr double kFlushSeconds = 30;
};

class RunFileOutput : public RunOutput {
 public:
  // `file` and `lock` exist on rank 0 only. Snapshots: on several ranks written collectively
  // with parallel HDF5, each rank its own particles at the rows of their ids (ids 0 … N−1, as
  // packings, text input and checkpoints give them); otherwise gathered to rank 0 in id
  // order. Collective.
  RunFileOutput(const Params& p, std::unique_ptr<RunLock> lock, std::unique_ptr<RunFile> file,
                const State& s, SpatialDomain& domain);
  void append_row(const Row& row) override;
  void flush() override;
  void flush_now_and_then() override;
  void write_snapshot(const Evaluation* e) override;
  void record_end(const StopRequest& end) override;
  std::int64_t rows() const override { return file_ ? file_->rows() : 0; }
  int snapshots() const override { return file_ ? file_->snapshots() : 0; }
  std::string run_id() const { return file_ ? file_->run_id() : ""; }
  int particles() const { return N_; }
  // Rank 0 could not write the run file or a checkpoint (disk full, file-size limit). The
  // other ranks wait in a collective, and HDF5 1.10 crashes when it closes such a file at
  // MPI_Finalize: says so, releases the lock and ends every rank now (exit status kExitOutput).
  [[noreturn]] void fault(const RunFileError& err);

 private:
  const Params& p_;
  const State& s_;
  SpatialDomain& domain_;
  std::unique_ptr<RunLock> lock_;  // goes after the file
  std::unique_ptr<RunFile> file_;
  int N_ = 0, ranks_ = 1;
  bool parallel_snapshots_ = false;
  GatheredState gathered_;
  Evaluation gathered_evaluation_;
  double last_flush_;
};

}  // namespace thicken
