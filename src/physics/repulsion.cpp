// Screened electrostatic-like repulsion (model.md §6).
#include "thicken/repulsion.hpp"

#include <algorithm>
#include <cmath>

namespace thicken {

Vec2 repulsion_force(double h, const Vec2& n, const RepulsionParams& p) {
  if (h > p.h_cut) return Vec2::Zero();
  const double hh = std::max(h, p.h_min);
  return -p.F0 * std::exp(-hh / p.lambda_D) * n;  // on i, away from j (n from i to j)
}

}  // namespace thicken
