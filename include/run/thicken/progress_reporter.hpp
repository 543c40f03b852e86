// The progress lines of a run (every -progress_every of -strain: strain, rate, η_r, contacts,
// steps/s and ETA) and its last lines: how it ended and the "done" line.
#pragma once
#include "thicken/observer.hpp"
#include <cstdint>
#include <functional>
#include <string>

namespace thicken {

// The ETA of the progress lines, from the pace measured since the run's kWarmupSteps-th step:
// the first steps (first factorisations, pair searches, warm-up of the adaptive lag) are not
// representative of the rest.
class Pace {
 public:
  static constexpr std::int64_t kWarmupSteps = 200;
  void record(std::int64_t steps, double strain, double wall) {
    if (steps == kWarmupSteps) strain_ = strain, wall_ = wall;
  }
  std::string eta_text(std::int64_t steps, double strain, double wall, double target) const;

 private:
  double strain_ = 0, wall_ = 0;
};

class ProgressReporter : public RunObserver {
 public:
  using Clock = std::function<double()>;
  // `next`: the fraction of `target` strain of the next line; `root`: the rank that prints.
  ProgressReporter(double target, double every, double next, bool root, Clock clock);
  void after_step(const StepContext& c) override;
  void report(const RunEnd& end) const override;
  void save(RunBookkeeping& b) const override { b.next_progress = next_; }

 private:
  double target_, every_, next_;
  bool root_;
  Clock clock_;
  double start_;
  Pace pace_;
};

}  // namespace thicken
