#include "thicken/steady_state.hpp"
#include "thicken/run_log.hpp"

namespace thicken {

void SteadyState::after_step(const StepContext& c) {
  if (c.state.box.strain < from_) return;
  time_ += c.dt;
  strain_sum_rate_ += c.rate * c.dt;
  stress_sum_ += row_value(c.row, "stress_xy") * c.dt;
}

// ⟨γ̇⟩ = strain/time over the window; η_r = ⟨σ_xy⟩/(η0 ℓ_z ⟨γ̇⟩) = ⟨σ̃⟩/⟨γ̇̃⟩.
double SteadyState::relative_viscosity() const {
  return thicken::relative_viscosity(stress_sum_ / time_, mean_rate());
}

void SteadyState::report(const RunEnd& end) const {
  if (!root_) return;
  const std::string& state = end.stop.state;
  if (time_ == 0 && (state == "completed" || state == "jammed"))
    say(stdout, "no steady state sampled: the run ended at strain %.4g, below -steady_from %g where the "
                "averages start (give a larger -strain, or a smaller -steady_from)\n", end.state->box.strain, from_);
  if (time_ > 0 && state != "interrupted")
    say(stdout, "steady state (strain >= %g): <shear_rate> = %.5g, eta_r = %.5g\n", from_, mean_rate(),
        relative_viscosity());
}

}  // namespace thicken
