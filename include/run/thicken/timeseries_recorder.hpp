// The time series of a run: every -timeseries_every-th step's row (the start state of the
// step, with its dt) and, when the run lands on its target strain, the row of the end state.
#pragma once
#include "thicken/observer.hpp"
#include "thicken/run_output.hpp"

namespace thicken {

class TimeSeriesRecorder : public RunObserver {
 public:
  // `root`: the rank that writes (rank 0).
  TimeSeriesRecorder(RunOutput& out, int every, bool root) : out_(out), every_(every), root_(root) {}
  void after_step(const StepContext& c) override;
  void finish(const RunEnd& end) override;
  void save(RunBookkeeping& b) const override { b.timeseries_rows = out_.rows(); }

 private:
  RunOutput& out_;
  int every_;
  bool root_;
};

}  // namespace thicken
