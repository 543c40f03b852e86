// Short-range electrostatic-like repulsion (model.md §6). Pure function of the gap.
#pragma once
#include "thicken/types.hpp"

namespace thicken {

struct RepulsionParams {
  double F0 = 1.0;         // force scale (code unit of force)
  double lambda_D = 0.05;  // decay length (a_s)
  double h_cut = 0.3;      // truncated for h > h_cut
  double h_min = 1e-5;     // evaluated at max(h, h_min)
};

// Force on i from j: −F0 exp(−h/λ_D) n (n from i to j), zero beyond h_cut.
Vec2 repulsion_force(double h, const Vec2& n, const RepulsionParams& p);

}  // namespace thicken
