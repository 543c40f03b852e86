#include "thicken/params.hpp"
#include <algorithm>

namespace thicken {

namespace {
// k_n and dt_max at a force scale of F0 (σ̃ ≤ 6π): δ_n/h_r ≈ 0.06 for a contact carrying F0,
// and a step of 1 t0 (docs/numerics.md).
constexpr double kStiffnessPerForce = 2e5;  // F0/a_s^{3/2} per F0 of force scale
constexpr double kStepTimesForce = 1.0;     // t0·F0
// η_r of a typical dense suspension, for the defaults under rate control.
constexpr double kRateControlViscosity = 50.0 / kStressUnit;
}  // namespace

double contact_force_scale(double stress) { return std::max(stress * kStressUnit, 1.0); }

double default_kn(double stress) { return kStiffnessPerForce * contact_force_scale(stress); }

double default_dt_max(double stress) { return kStepTimesForce / contact_force_scale(stress); }

double defaults_stress(const Params& p) {
  return p.control == Control::stress ? p.stress : kRateControlViscosity * p.shear_rate;
}

double largest_step(const Params& p) { return p.dt_max > 0 ? p.dt_max : default_dt_max(defaults_stress(p)); }

double jam_rate(const Params& p) { return p.control == Control::stress ? p.stress / p.jam_viscosity : 0.0; }

}  // namespace thicken
