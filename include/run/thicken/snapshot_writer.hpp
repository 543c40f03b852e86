// The snapshots of a run: one before the first step at or beyond each multiple of
// -snapshot_every, and the run file's last record: the final state with its velocities and
// the /state attribute (a completed or jammed run; both go before the final checkpoint, so
// that a run killed in between is complete on disk or continues from the previous
// checkpoint and ends the same), or the last configuration reached (a failed run).
#pragma once
#include "thicken/observer.hpp"
#include "thicken/run_output.hpp"

namespace thicken {

class SnapshotWriter : public RunObserver {
 public:
  SnapshotWriter(RunOutput& out, double every, double next) : out_(out), every_(every), next_(next) {}
  void before_step(const State& s, const Evaluation& e) override;
  void finish(const RunEnd& end) override;
  void save(RunBookkeeping& b) const override {
    b.next_snapshot = next_;
    b.snapshots = out_.snapshots();
  }

 private:
  RunOutput& out_;
  double every_, next_;  // strain of the next snapshot
};

}  // namespace thicken
