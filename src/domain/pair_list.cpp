#include "thicken/pair_list.hpp"
#include <algorithm>
#include <cmath>

namespace thicken {

PairGeometry pair_geometry(const Box& box, const Particles& p, int i, int j) {
  const auto s = box.separation(p.pos[i], p.pos[j]);
  PairGeometry g;
  g.d = s.d;
  g.ky = s.ky;
  g.r = s.d.norm();
  g.n = s.d / g.r;
  g.h = g.r - p.radius[i] - p.radius[j];
  return g;
}

bool PairList::needs_rebuild(const Box& box, const Particles& p) const {
  if (static_cast<int>(moved_.size()) != p.size()) return true;
  double max_moved = 0;
  for (const Vec2& m : moved_) max_moved = std::max(max_moved, m.norm());
  // A pair vector of length up to `reach` is sheared by Δγ·reach along x.
  const double a_max = *std::max_element(p.radius.begin(), p.radius.end());
  const double reach = 2 * a_max + range_ + skin_;
  return 2 * max_moved + std::abs(box.strain - strain_at_build_) * reach > skin_;
}

bool PairList::update(const Box& box, const Particles& p, bool force) {
  if (!force && !needs_rebuild(box, p)) return false;
  std::unordered_map<std::uint64_t, ContactSprings> history;
  for (const Pair& q : pairs_)
    if (q.contact) history.emplace(pair_key(p.id[q.i], p.id[q.j]), q.springs);
  pairs_.clear();
  for (const auto& [i, j] : find_pairs(box, p.pos, p.radius, range_ + skin_)) {
    Pair q;
    q.i = i;
    q.j = j;
    if (auto it = history.find(pair_key(p.id[i], p.id[j])); it != history.end()) {
      q.contact = true;
      q.springs = it->second;
    }
    pairs_.push_back(q);
  }
  moved_.assign(p.size(), Vec2::Zero());
  strain_at_build_ = box.strain;
  ++rebuilds_;
  return true;
}

std::vector<PairIndex> PairList::indices() const {
  std::vector<PairIndex> out;
  out.reserve(pairs_.size());
  for (const Pair& q : pairs_) out.emplace_back(q.i, q.j);
  return out;
}

}  // namespace thicken
