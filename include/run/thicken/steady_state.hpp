// The steady-state averages a run reports at its end: ∫γ̇ dt, ∫dt and ∫σ_xy dt over the steps
// that end at strain -steady_from or beyond.
#pragma once
#include "thicken/observer.hpp"

namespace thicken {

class SteadyState : public RunObserver {
 public:
  // `root`: the rank that prints.
  SteadyState(double from, const RunBookkeeping& saved, bool root)
      : from_(from), strain_sum_rate_(saved.strain_sum_rate), stress_sum_(saved.stress_sum),
        time_(saved.time_steady), root_(root) {}
  void after_step(const StepContext& c) override;
  void report(const RunEnd& end) const override;
  void save(RunBookkeeping& b) const override {
    b.strain_sum_rate = strain_sum_rate_;
    b.time_steady = time_;
    b.stress_sum = stress_sum_;
  }
  double mean_rate() const { return strain_sum_rate_ / time_; }
  double relative_viscosity() const;

 private:
  double from_;
  // ∫dt is not stored beside ∫γ̇ dt: vectorised together, their additions kept ∫γ̇ dt from the
  // fused multiply-add that ∫σ_xy dt gets, which changes the sum in its last bits.
  double strain_sum_rate_, stress_sum_, time_;
  bool root_;
};

}  // namespace thicken
