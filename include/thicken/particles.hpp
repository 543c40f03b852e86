// Particle state as a structure of arrays. Velocities are stored relative to the imposed
// flow (Ũ = U − u∞(R), W̃ = Ω − Ω∞), which makes them independent of the Lees–Edwards image.
#pragma once
#include "thicken/types.hpp"
#include <vector>

namespace thicken {

struct Particles {
  std::vector<std::int64_t> id;  // global id, fixed for the life of a run
  std::vector<Vec2> pos;
  std::vector<double> radius;
  std::vector<double> psi;       // body orientation, dψ/dt = Ω
  std::vector<Vec2> U;           // non-affine velocity Ũ
  std::vector<double> W;         // Ω − Ω∞

  int size() const { return static_cast<int>(pos.size()); }
  void resize(int n) {
    id.resize(n);
    pos.resize(n, Vec2::Zero());
    radius.resize(n, 1.0);
    psi.resize(n, 0.0);
    U.resize(n, Vec2::Zero());
    W.resize(n, 0.0);
  }
};

// Ω∞ = −γ̇/2 for u∞ = γ̇ y x̂ (ẑ out of the plane).
inline double affine_omega(double shear_rate) { return -0.5 * shear_rate; }

}  // namespace thicken
