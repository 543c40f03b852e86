#include "thicken/snapshot_writer.hpp"
#include "thicken/stages.hpp"

namespace thicken {

void SnapshotWriter::before_step(const State& s, const Evaluation& e) {
  if (s.box.strain < next_) return;
  StageScope io(Stage::io);
  out_.write_snapshot(&e);
  next_ += every_;
}

void SnapshotWriter::finish(const RunEnd& end) {
  if (end.stop.state == "failed") {
    out_.write_snapshot(nullptr);
  } else if (end.stop.state == "completed" || end.stop.state == "jammed") {
    out_.write_snapshot(end.evaluation);
    out_.record_end(end.stop);
  }
}

}  // namespace thicken
