// Non-affine velocities and histograms (docs/analysis.md §3–4).
#include "thicken/analysis.hpp"
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace thicken {

Box Snapshot::box() const {
  Box b;
  b.Lx = Lx;
  b.Ly = Ly;
  b.strain = le_offset / Ly;  // offset() = γ L_y mod L_x = le_offset
  return b;
}

NonAffine non_affine(const Box& box, const std::vector<Vec2>& pos, const std::vector<Vec2>& vel,
                     const std::vector<double>& omega, double shear_rate, double a_s) {
  const std::size_t n = pos.size();
  if (vel.size() != n || omega.size() != n)
    throw std::invalid_argument("non_affine: position, velocity and omega sizes differ");
  NonAffine v;
  v.ux.resize(n);
  v.uy.resize(n);
  v.w.resize(n);
  v.vx.resize(n);
  v.vy.resize(n);
  v.wn.resize(n);
  const double omega_inf = -0.5 * shear_rate;  // Ω∞ of u∞ = γ̇ y x̂, ẑ out of the plane
  const double vscale = shear_rate * a_s;
  for (std::size_t i = 0; i < n; ++i) {
    Vec2 r = pos[i], U = vel[i];
    box.wrap(r, U, shear_rate);  // y in [0, L_y), U_x shifted with the image
    v.ux[i] = U.x() - shear_rate * r.y();
    v.uy[i] = U.y();
    v.w[i] = omega[i] - omega_inf;
    v.vx[i] = vscale != 0 ? v.ux[i] / vscale : kNaN;
    v.vy[i] = vscale != 0 ? v.uy[i] / vscale : kNaN;
    v.wn[i] = shear_rate != 0 ? v.w[i] / shear_rate : kNaN;
  }
  return v;
}

Histogram::Histogram(double lo_, double hi_, int bins) : lo(lo_), hi(hi_) {
  if (bins < 1) throw std::invalid_argument("histogram: bins must be >= 1");
  if (!(hi_ > lo_)) throw std::invalid_argument("histogram: the upper edge must exceed the lower");
  counts.assign(bins, 0.0);
}

void Histogram::add(double x) {
  if (std::isnan(x)) {
    invalid += 1;
    return;
  }
  if (x < lo) {
    below += 1;
    return;
  }
  if (x > hi) {
    above += 1;
    return;
  }
  const int k = std::min(bins() - 1, static_cast<int>((x - lo) / width()));
  counts[k] += 1;
}

double Histogram::in_range() const {
  double s = 0;
  for (double c : counts) s += c;
  return s;
}

std::vector<double> Histogram::density() const {
  const double t = total();
  std::vector<double> d(counts.size(), kNaN);
  if (t > 0)
    for (std::size_t k = 0; k < counts.size(); ++k) d[k] = counts[k] / (t * width());
  return d;
}

void Histogram::merge(const Histogram& o) {
  if (o.counts.size() != counts.size()) throw std::invalid_argument("histogram: merging different layouts");
  for (std::size_t k = 0; k < counts.size(); ++k) counts[k] += o.counts[k];
  below += o.below;
  above += o.above;
  invalid += o.invalid;
}

}  // namespace thicken
