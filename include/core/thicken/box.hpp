// The periodic simulation box with Lees–Edwards boundaries (model.md §8).
// Owns the geometry only: minimum image, wrapping, affine flow. Knows nothing of particles.
#pragma once
#include "thicken/types.hpp"

namespace thicken {

struct Box {
  double Lx = 1, Ly = 1;
  double strain = 0;  // accumulated strain γ; the image above is shifted by γ L_y (mod L_x)

  double area() const { return Lx * Ly; }
  // Lees–Edwards offset Δx = γ L_y mod L_x, in [0, L_x).
  double offset() const;

  // Nearest image of j seen from i: d = R_j + ky (Δx, L_y) + kx (L_x, 0) − R_i.
  // ky says which y-image was used; the absolute velocity of that image of j is
  // U_j + ky γ̇ L_y x̂ (the affine velocity is continuous across the boundary).
  struct Separation {
    Vec2 d;
    int ky;
  };
  Separation separation(const Vec2& ri, const Vec2& rj) const;

  // Maps r into [0, L_x) × [0, L_y). Crossing y = L_y upward re-enters at (x − Δx, y − L_y);
  // returns the net number of upward crossings (negative for downward).
  int wrap(Vec2& r) const;
  // Same, and shifts an absolute velocity by −(crossings) γ̇ L_y x̂.
  void wrap(Vec2& r, Vec2& U, double shear_rate) const;

  // u∞(R) = γ̇ y x̂
  static Vec2 affine_velocity(const Vec2& r, double shear_rate) { return Vec2(shear_rate * r.y(), 0); }
};

}  // namespace thicken
