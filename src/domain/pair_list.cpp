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
  const double reach = 2 * a_max_ + range_ + skin_;
  return 2 * max_moved + std::abs(box.strain - strain_at_build_) * reach > skin_;
}

SpringHistory PairList::history(const Particles& p) const {
  SpringHistory h;
  for (const Pair& q : pairs_)
    if (q.contact) h.emplace(pair_key(p.id[q.i], p.id[q.j]), q.springs);
  return h;
}

void canonical_order(const Particles& p, std::vector<Pair>& pairs) {
  for (Pair& q : pairs)
    if (p.id[q.i] > p.id[q.j]) std::swap(q.i, q.j);
  std::sort(pairs.begin(), pairs.end(), [&](const Pair& a, const Pair& b) {
    return std::make_pair(p.id[a.i], p.id[a.j]) < std::make_pair(p.id[b.i], p.id[b.j]);
  });
}

void PairList::build(const Box& box, const Particles& p, double a_max, const SpringHistory& history) {
  const int owned = p.owned();
  pairs_.clear();
  for (const auto& [i, j] : find_pairs(box, p.pos, p.radius, range_ + skin_)) {
    if (i >= owned && j >= owned) continue;
    Pair q;
    q.i = i;
    q.j = j;
    const std::uint64_t key = pair_key(p.id[i], p.id[j]);
    if (auto it = history.find(key); it != history.end()) {
      q.contact = true;
      q.springs = it->second;
    }
    pairs_.push_back(q);
  }
  canonical_order(p, pairs_);
  moved_.assign(p.size(), Vec2::Zero());
  strain_at_build_ = box.strain;
  a_max_ = a_max;
  ++rebuilds_;
}

bool PairList::update(const Box& box, const Particles& p, bool force) {
  if (!force && !needs_rebuild(box, p)) return false;
  build(box, p, *std::max_element(p.radius.begin(), p.radius.end()), history(p));
  return true;
}

void PairList::indices(std::vector<PairIndex>& out) const {
  out.clear();
  for (const Pair& q : pairs_) out.emplace_back(q.i, q.j);
}

}  // namespace thicken
