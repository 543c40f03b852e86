#include "thicken/checkpoint_policy.hpp"
#include "thicken/ranks.hpp"
#include "thicken/stages.hpp"

namespace thicken {

CheckpointPolicy::CheckpointPolicy(const Params& p, double strain, bool root, Capture capture, Commit commit,
                                   Clock clock)
    : every_strain_(p.checkpoint_every_strain), every_minutes_(p.checkpoint_every_minutes), target_(p.strain),
      last_steps_strain_(kLastStepsStrain * p.dstrain_max), root_(root), capture_(std::move(capture)),
      commit_(std::move(commit)), clock_(std::move(clock)), strain_(strain),
      next_(every_strain_ > 0 ? next_multiple(strain, every_strain_) : HUGE_VAL), last_(clock_()) {}

void CheckpointPolicy::between_steps(const StepContext& c, const StopRequest* stop) {
  strain_ = c.state.box.strain;
  const bool clock_due = max_over_ranks(root_ && every_minutes_ > 0 && clock_() - last_ >= 60 * every_minutes_);
  if (stop || c.landed || strain_ >= next_ || clock_due) pending_ = capture_();
  if (c.landed && before_last_ && before_last_strain_ == c.strain_before) commit(*before_last_);
  if (!c.landed && strain_ + last_steps_strain_ >= target_) {
    before_last_ = pending_ ? *pending_ : capture_();
    before_last_strain_ = strain_;
  }
}

void CheckpointPolicy::next_evaluated() {
  if (pending_) commit(*pending_);
  pending_.reset();
}

void CheckpointPolicy::finish(const RunEnd& end) {
  if (end.stop.state != "failed") next_evaluated();
  pending_.reset();
}

void CheckpointPolicy::commit(const Checkpoint& c) {
  StageScope io(Stage::io);
  last_ = clock_();
  if (every_strain_ > 0) next_ = next_multiple(strain_, every_strain_);
  commit_(c);
}

}  // namespace thicken
