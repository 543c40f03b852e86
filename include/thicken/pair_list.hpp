// The interacting pairs of a configuration and the contact history they carry.
// A Verlet-style list: pairs within h_cut + skin, rebuilt only when the particles have moved
// (non-affinely, or by the affine deformation of a pair vector) far enough that a pair could
// have entered the range. Contact springs are keyed by global ids and survive rebuilds.
#pragma once
#include "thicken/contact.hpp"
#include "thicken/pairs.hpp"
#include "thicken/particles.hpp"
#include <unordered_map>

namespace thicken {

struct Pair {
  int i, j;                 // local indices, i < j
  bool contact = false;     // springs exist (the pair touched and has not opened since)
  ContactSprings springs;
};

// Geometry of a pair in the current configuration (nearest Lees–Edwards image).
struct PairGeometry {
  Vec2 d;      // R_j(image) − R_i
  Vec2 n;      // d / r
  double r;    // centre distance
  double h;    // surface gap r − a_i − a_j
  int ky;      // y-image of j used (absolute image velocity U_j + ky γ̇ L_y x̂)
};

PairGeometry pair_geometry(const Box& box, const Particles& p, int i, int j);

class PairList {
 public:
  PairList(double range, double skin) : range_(range), skin_(skin) {}

  // Rebuilds if needed (or if forced); returns true when the list (and so the sparsity
  // pattern of the resistance matrix) changed.
  bool update(const Box& box, const Particles& p, bool force = false);
  // Non-affine displacements since the last build, to decide when to rebuild.
  void add_displacement(int i, const Vec2& non_affine_step) { moved_[i] += non_affine_step; }

  std::vector<Pair>& pairs() { return pairs_; }
  const std::vector<Pair>& pairs() const { return pairs_; }
  std::vector<PairIndex> indices() const;
  int rebuilds() const { return rebuilds_; }

  // The rebuild bookkeeping, for checkpoints: displacements since the last build (indexed
  // like the particles; empty before the first build) and the strain at that build.
  const std::vector<Vec2>& moved() const { return moved_; }
  double strain_at_build() const { return strain_at_build_; }
  // Puts back a list saved with the accessors above (local indices of the same particles).
  void restore(std::vector<Pair> pairs, std::vector<Vec2> moved, double strain_at_build, int rebuilds) {
    pairs_ = std::move(pairs);
    moved_ = std::move(moved);
    strain_at_build_ = strain_at_build;
    rebuilds_ = rebuilds;
  }

 private:
  double range_, skin_;
  std::vector<Pair> pairs_;
  std::vector<Vec2> moved_;
  double strain_at_build_ = 0;
  int rebuilds_ = 0;
  bool needs_rebuild(const Box& box, const Particles& p) const;
};

// Key of an unordered pair of global ids.
inline std::uint64_t pair_key(std::int64_t a, std::int64_t b) {
  if (a > b) std::swap(a, b);
  return (static_cast<std::uint64_t>(a) << 32) ^ static_cast<std::uint64_t>(b);
}

}  // namespace thicken
