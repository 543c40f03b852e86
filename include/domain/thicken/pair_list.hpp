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

// Contact springs by pair_key of the two global ids.
using SpringHistory = std::unordered_map<std::uint64_t, ContactSprings>;

class PairList {
 public:
  PairList(double range, double skin) : range_(range), skin_(skin) {}

  // Whether a pair could have entered the range since the last build, judged from this
  // rank's particles (the decomposition combines the ranks' answers; the criterion is
  // monotone in the largest displacement, so "any rank" is the global answer).
  bool needs_rebuild(const Box& box, const Particles& p) const;
  // Rebuilds from the pairs within range + skin of which at least one particle is owned
  // (ghost–ghost pairs belong to other ranks), oriented so that id_i < id_j and sorted by
  // (id_i, id_j): the order, and so every sum over pairs, does not depend on the local
  // numbering. Springs come from `history` (that of the list before, by global ids, plus
  // what migrated particles brought). a_max is the largest radius of the whole system.
  void build(const Box& box, const Particles& p, double a_max, const SpringHistory& history);
  // Serial convenience: rebuilds if needed (or forced); true when the list changed.
  bool update(const Box& box, const Particles& p, bool force = false);
  // The springs of the pairs in contact, by pair_key.
  SpringHistory history(const Particles& p) const;
  // Non-affine displacements since the last build, to decide when to rebuild.
  void add_displacement(int i, const Vec2& non_affine_step) { moved_[i] += non_affine_step; }

  std::vector<Pair>& pairs() { return pairs_; }
  const std::vector<Pair>& pairs() const { return pairs_; }
  // The (i, j) of every pair, into `out` (its storage reused from call to call).
  void indices(std::vector<PairIndex>& out) const;
  int rebuilds() const { return rebuilds_; }
  double a_max() const { return a_max_; }

  // The rebuild bookkeeping, for checkpoints: displacements since the last build (indexed
  // like the particles; empty before the first build) and the strain at that build.
  const std::vector<Vec2>& moved() const { return moved_; }
  double strain_at_build() const { return strain_at_build_; }
  // Puts back a list saved with the accessors above (local indices of the same particles).
  void restore(std::vector<Pair> pairs, std::vector<Vec2> moved, double strain_at_build, int rebuilds,
               double a_max) {
    pairs_ = std::move(pairs);
    moved_ = std::move(moved);
    strain_at_build_ = strain_at_build;
    rebuilds_ = rebuilds;
    a_max_ = a_max;
  }

 private:
  double range_, skin_;
  std::vector<Pair> pairs_;
  std::vector<Vec2> moved_;
  double strain_at_build_ = 0;
  double a_max_ = 0;
  int rebuilds_ = 0;
};

// Orders pairs by (id_i, id_j) after orienting each so that id_i < id_j.
void canonical_order(const Particles& p, std::vector<Pair>& pairs);

// Key of an unordered pair of global ids.
inline std::uint64_t pair_key(std::int64_t a, std::int64_t b) {
  if (a > b) std::swap(a, b);
  return (static_cast<std::uint64_t>(a) << 32) ^ static_cast<std::uint64_t>(b);
}

}  // namespace thicken
