// When a run writes its checkpoint: every -checkpoint_every_strain of strain, every
// -checkpoint_every_minutes of wall time (rank 0's clock), at a stop and at the end. Only a
// state whose next evaluation succeeded is checkpointed (a fault keeps the last good one),
// except at a stop, where there is no next evaluation. Writing one never changes the
// trajectory.
//
// Near the end the state before each step is kept: the state before the last (shortened)
// step becomes the previous checkpoint and the final state the last, so that a larger
// -strain continues from the former, as a run straight to that strain would have gone on.
#pragma once
#include "thicken/observer.hpp"
#include <cmath>
#include <functional>
#include <optional>

namespace thicken {

// The first multiple of `every` above x.
inline double next_multiple(double x, double every) { return (std::floor(x / every) + 1) * every; }

class CheckpointPolicy : public RunObserver {
 public:
  // Within this many -dstrain_max of -strain, the state before each step is kept: one of them
  // is the state before the last step (a step's strain is at most dstrain_max at its start
  // rate; the margin covers a rate that grows within the step).
  static constexpr double kLastStepsStrain = 4;
  using Capture = std::function<Checkpoint()>;               // collective
  using Commit = std::function<void(const Checkpoint&)>;     // writes it (on rank 0)
  using Clock = std::function<double()>;
  // `strain`: where the run starts; `root`: the rank whose clock counts.
  CheckpointPolicy(const Params& p, double strain, bool root, Capture capture, Commit commit, Clock clock);
  void between_steps(const StepContext& c, const StopRequest* stop) override;
  void next_evaluated() override;
  void finish(const RunEnd& end) override;

 private:
  void commit(const Checkpoint& c);

  double every_strain_, every_minutes_, target_, last_steps_strain_;
  bool root_;
  Capture capture_;
  Commit commit_;
  Clock clock_;
  double strain_, next_, last_;       // the current strain, the next checkpoint's, the last one's wall time
  std::optional<Checkpoint> pending_;  // captured after this step, written after the next evaluation
  std::optional<Checkpoint> before_last_;
  double before_last_strain_ = NAN;
};

}  // namespace thicken
