#include "thicken/timeseries_recorder.hpp"
#include "thicken/stages.hpp"

namespace thicken {

void TimeSeriesRecorder::after_step(const StepContext& c) {
  if (!root_ || c.state.step % every_ != 0) return;
  StageScope io(Stage::io);
  out_.append_row(c.row);
  out_.flush_now_and_then();
}

void TimeSeriesRecorder::finish(const RunEnd& end) {
  if (root_ && end.landed && end.stop.state == "completed") out_.append_row(end.row);
}

}  // namespace thicken
