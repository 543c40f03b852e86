// Particle state as a structure of arrays. Velocities are stored relative to the imposed
// flow (Ũ = U − u∞(R), W̃ = Ω − Ω∞), which makes them independent of the Lees–Edwards image.
#pragma once
#include "thicken/types.hpp"
#include <vector>

namespace thicken {

// Under the spatial decomposition (domain.hpp) the arrays hold this rank's particles, ordered
// by id, followed by `ghosts` copies of particles owned by other ranks.
struct Particles {
  std::vector<std::int64_t> id;  // global id, fixed for the life of a run
  std::vector<Vec2> pos;
  std::vector<double> radius;
  std::vector<double> psi;       // body orientation, dψ/dt = Ω
  std::vector<Vec2> U;           // non-affine velocity Ũ
  std::vector<double> W;         // Ω − Ω∞

  int ghosts = 0;

  int size() const { return static_cast<int>(pos.size()); }  // owned + ghosts
  int owned() const { return size() - ghosts; }
  // Particle k takes the state of particle i of `from`.
  void copy_from(int k, const Particles& from, int i) {
    id[k] = from.id[i];
    pos[k] = from.pos[i];
    radius[k] = from.radius[i];
    psi[k] = from.psi[i];
    U[k] = from.U[i];
    W[k] = from.W[i];
  }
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
