// Gap-binned pair statistics: C_vx, C_vy, C_ω and g(h) (docs/analysis.md §5–6).
#include "thicken/analysis.hpp"
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace thicken {

GapBins::GapBins(double h_r_, double range_, int uniform_) : h_r(h_r_), range(range_), uniform(uniform_) {
  if (uniform < 1) throw std::invalid_argument("gap bins: the number of bins must be >= 1");
  if (!(range > 0)) throw std::invalid_argument("gap bins: the range must be positive");
  if (!(range / uniform > h_r))
    throw std::invalid_argument("gap bins: the bin width range/bins must exceed h_r (the contact bin)");
}

double GapBins::lo(int k) const {
  if (k == 0) return 0.0;
  if (k == 1) return h_r;
  return range * (k - 1) / uniform;
}

double GapBins::hi(int k) const {
  if (k == 0) return h_r;
  return k == uniform ? range : range * k / uniform;
}

int GapBins::bin(double h) const {
  if (h < h_r) return 0;
  if (!(h < range)) return -1;
  const int k = static_cast<int>(std::floor(h * uniform / range)) + 1;
  return std::clamp(k, 1, uniform);
}

std::vector<int> classify_species(const std::vector<double>& radius, double a_small, double a_large) {
  std::vector<int> s(radius.size(), kSmall);
  if (!(a_large > a_small)) return s;
  const double cut = 0.5 * (a_small + a_large);
  for (std::size_t i = 0; i < radius.size(); ++i) s[i] = radius[i] > cut ? kLarge : kSmall;
  return s;
}

PairStatistics::PairStatistics(const GapBins& b) : bins(b) {
  const std::size_t n = b.size();
  for (auto* v : {&pairs, &pairs_ss, &pairs_sl, &pairs_ll, &ideal_ss, &ideal_sl, &ideal_ll, &vxvx, &vyvy, &ww})
    v->assign(n, 0.0);
}

void PairStatistics::merge(const PairStatistics& o) {
  if (o.pairs.size() != pairs.size()) throw std::invalid_argument("pair statistics: merging different bins");
  particles += o.particles;
  sum_vx2 += o.sum_vx2;
  sum_vy2 += o.sum_vy2;
  sum_w2 += o.sum_w2;
  auto add = [](std::vector<double>& a, const std::vector<double>& b) {
    for (std::size_t k = 0; k < a.size(); ++k) a[k] += b[k];
  };
  add(pairs, o.pairs);
  add(pairs_ss, o.pairs_ss);
  add(pairs_sl, o.pairs_sl);
  add(pairs_ll, o.pairs_ll);
  add(ideal_ss, o.ideal_ss);
  add(ideal_sl, o.ideal_sl);
  add(ideal_ll, o.ideal_ll);
  add(vxvx, o.vxvx);
  add(vyvy, o.vyvy);
  add(ww, o.ww);
}

double ideal_pair_count(double n_pairs, double R, double h_lo, double h_hi, double area) {
  const double r0 = std::max(0.0, R + h_lo), r1 = std::max(0.0, R + h_hi);
  return n_pairs * kPi * (r1 * r1 - r0 * r0) / area;
}

void accumulate_pairs(PairStatistics& acc, const Box& box, const std::vector<Vec2>& pos,
                      const std::vector<double>& radius, const std::vector<int>& species,
                      const NonAffine& v, const std::vector<PairIndex>& pairs) {
  const std::size_t n = pos.size();
  if (radius.size() != n || species.size() != n || v.vx.size() != n || v.vy.size() != n || v.wn.size() != n)
    throw std::invalid_argument("accumulate_pairs: array sizes differ");
  const GapBins& b = acc.bins;
  double count[2] = {0, 0}, asum[2] = {0, 0};
  for (std::size_t i = 0; i < n; ++i) {
    count[species[i]] += 1;
    asum[species[i]] += radius[i];
    acc.sum_vx2 += v.vx[i] * v.vx[i];
    acc.sum_vy2 += v.vy[i] * v.vy[i];
    acc.sum_w2 += v.wn[i] * v.wn[i];
  }
  acc.particles += double(n);
  for (const auto& [i, j] : pairs) {
    const double h = box.separation(pos[i], pos[j]).d.norm() - radius[i] - radius[j];
    const int k = b.bin(h);
    if (k < 0) continue;
    acc.pairs[k] += 1;
    const int s = species[i] + species[j];
    (s == 0 ? acc.pairs_ss : s == 1 ? acc.pairs_sl : acc.pairs_ll)[k] += 1;
    acc.vxvx[k] += v.vx[i] * v.vx[j];
    acc.vyvy[k] += v.vy[i] * v.vy[j];
    acc.ww[k] += v.wn[i] * v.wn[j];
  }
  const double area = box.area();
  const double as = count[kSmall] > 0 ? asum[kSmall] / count[kSmall] : 0;
  const double al = count[kLarge] > 0 ? asum[kLarge] / count[kLarge] : 0;
  const double nss = 0.5 * count[kSmall] * (count[kSmall] - 1);
  const double nsl = count[kSmall] * count[kLarge];
  const double nll = 0.5 * count[kLarge] * (count[kLarge] - 1);
  for (int k = 0; k < b.size(); ++k) {
    if (nss > 0) acc.ideal_ss[k] += ideal_pair_count(nss, 2 * as, b.lo(k), b.hi(k), area);
    if (nsl > 0) acc.ideal_sl[k] += ideal_pair_count(nsl, as + al, b.lo(k), b.hi(k), area);
    if (nll > 0) acc.ideal_ll[k] += ideal_pair_count(nll, 2 * al, b.lo(k), b.hi(k), area);
  }
}

void accumulate_configuration(PairStatistics& acc, const Box& box, const std::vector<Vec2>& pos,
                              const std::vector<double>& radius, const std::vector<int>& species,
                              const NonAffine& v) {
  accumulate_pairs(acc, box, pos, radius, species, v, find_pairs(box, pos, radius, acc.bins.range));
}

Correlations correlations(const PairStatistics& s) {
  Correlations c;
  const int nb = s.bins.size();
  auto ratio = [](double a, double b) { return b > 0 ? a / b : kNaN; };
  if (s.particles > 0) {
    c.mean_vx2 = s.sum_vx2 / s.particles;
    c.mean_vy2 = s.sum_vy2 / s.particles;
    c.mean_w2 = s.sum_w2 / s.particles;
  }
  for (int k = 0; k < nb; ++k) {
    c.lo.push_back(s.bins.lo(k));
    c.hi.push_back(s.bins.hi(k));
    c.mid.push_back(0.5 * (s.bins.lo(k) + s.bins.hi(k)));
    c.pairs.push_back(s.pairs[k]);
    const double np = s.pairs[k];
    c.C_vx.push_back(np > 0 && c.mean_vx2 > 0 ? s.vxvx[k] / np / c.mean_vx2 : kNaN);
    c.C_vy.push_back(np > 0 && c.mean_vy2 > 0 ? s.vyvy[k] / np / c.mean_vy2 : kNaN);
    c.C_w.push_back(np > 0 && c.mean_w2 > 0 ? s.ww[k] / np / c.mean_w2 : kNaN);
    c.g.push_back(ratio(s.pairs[k], s.ideal_ss[k] + s.ideal_sl[k] + s.ideal_ll[k]));
    c.g_ss.push_back(ratio(s.pairs_ss[k], s.ideal_ss[k]));
    c.g_sl.push_back(ratio(s.pairs_sl[k], s.ideal_sl[k]));
    c.g_ll.push_back(ratio(s.pairs_ll[k], s.ideal_ll[k]));
  }
  return c;
}

}  // namespace thicken
