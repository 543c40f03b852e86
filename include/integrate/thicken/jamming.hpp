// Shear-jamming detection (model.md §7): under stress control a run whose strain advances at
// a rate |Δγ/Δt| below a threshold for a number of consecutive steps is recorded as jammed
// and stopped.
#pragma once
#include <cmath>

namespace thicken {

class JamDetector {
 public:
  JamDetector(double rate_threshold, int steps) : threshold_(rate_threshold), steps_(steps) {}
  // Feeds one step's shear rate; true once the run counts as jammed.
  bool update(double rate) {
    run_ = std::abs(rate) < threshold_ ? run_ + 1 : 0;
    return run_ >= steps_;
  }
  int slow_steps() const { return run_; }
  // Continues a count saved by a checkpoint.
  void restore(int slow_steps) { run_ = slow_steps; }

 private:
  double threshold_;
  int steps_;
  int run_ = 0;
};

}  // namespace thicken
