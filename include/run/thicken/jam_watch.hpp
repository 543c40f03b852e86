// Stops a stress-controlled run that shear-jams (JamDetector, jamming.hpp): state jammed,
// with the threshold and the strain in the message. Also a run whose strain advances less
// than kStallStrain in p.jam_stall_steps steps (params.hpp): state jammed, "arrested", with
// the last dt and η_r. That window starts afresh at a restart.
#pragma once
#include "thicken/observer.hpp"
#include "thicken/jamming.hpp"
#include <cstdint>
#include <optional>

namespace thicken {

class JamWatch : public RunObserver {
 public:
  // The threshold is jam_rate(p) (params.hpp), for p.jam_steps consecutive steps;
  // `slow_steps`: the count a checkpoint saved. Under rate control nothing is watched.
  JamWatch(const Params& p, int slow_steps);
  void after_step(const StepContext& c) override;
  const StopRequest* wants_stop() const override { return stop_ ? &*stop_ : nullptr; }
  void save(RunBookkeeping& b) const override { b.jam_slow_steps = jam_.slow_steps(); }

 private:
  const Params& p_;
  double rate_;
  JamDetector jam_;
  std::int64_t window_step_ = -1;  // the stall window's first step and strain
  double window_strain_ = 0;
  std::optional<StopRequest> stop_;
  void watch_progress(const StepContext& c);
};

}  // namespace thicken
