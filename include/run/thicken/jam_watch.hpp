// Stops a stress-controlled run that shear-jams (JamDetector, jamming.hpp): state jammed,
// with the threshold and the strain in the message.
#pragma once
#include "thicken/observer.hpp"
#include "thicken/jamming.hpp"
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
  std::optional<StopRequest> stop_;
};

}  // namespace thicken
