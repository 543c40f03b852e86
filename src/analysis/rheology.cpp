// Steady-state rheology from the time series, block averages and the flow state
// (docs/analysis.md §1–2).
#include "thicken/analysis.hpp"
#include <algorithm>
#include <cmath>

namespace thicken {

namespace {

double at(const std::vector<double>& v, std::size_t k) { return k < v.size() ? v[k] : kNaN; }

// Σ w x / Σ w over the samples, or NaN when the column is missing.
double weighted_mean(const std::vector<double>& w, const std::vector<double>& x) {
  if (x.empty()) return kNaN;
  double s = 0, sw = 0;
  for (std::size_t k = 0; k < w.size(); ++k) {
    s += w[k] * x[k];
    sw += w[k];
  }
  return sw > 0 ? s / sw : kNaN;
}

}  // namespace

BlockEstimate block_ratio(const std::vector<double>& c, const std::vector<double>& w,
                          const std::vector<double>& a, const std::vector<double>& b, int blocks) {
  BlockEstimate out;
  const std::size_t n = c.size();
  if (n == 0 || w.size() != n || a.size() != n || (!b.empty() && b.size() != n)) return out;
  auto den_of = [&](std::size_t k) { return b.empty() ? 1.0 : b[k]; };
  double num = 0, den = 0;
  for (std::size_t k = 0; k < n; ++k) {
    num += w[k] * a[k];
    den += w[k] * den_of(k);
  }
  out.value = den != 0 ? num / den : kNaN;
  const double c0 = c.front(), span = c.back() - c.front();
  if (blocks < 2 || !(span > 0)) return out;
  std::vector<double> bn(blocks, 0.0), bd(blocks, 0.0);
  std::vector<int> used(blocks, 0);
  for (std::size_t k = 0; k < n; ++k) {
    int j = static_cast<int>(std::floor((c[k] - c0) / span * blocks));
    j = std::clamp(j, 0, blocks - 1);
    bn[j] += w[k] * a[k];
    bd[j] += w[k] * den_of(k);
    used[j] = 1;
  }
  for (int j = 0; j < blocks; ++j) {
    if (!used[j] || bd[j] == 0) continue;
    out.lo.push_back(c0 + span * j / blocks);
    out.hi.push_back(c0 + span * (j + 1) / blocks);
    out.block_value.push_back(bn[j] / bd[j]);
  }
  const std::size_t m = out.block_value.size();
  if (m >= 2) {
    double mean = 0;
    for (double v : out.block_value) mean += v;
    mean /= m;
    double ss = 0;
    for (double v : out.block_value) ss += (v - mean) * (v - mean);
    out.error = std::sqrt(ss / (m - 1)) / std::sqrt(double(m));
  }
  return out;
}

namespace {

// The samples of the steady window: the intervals [row k, row k+1), k = k0 .. n−2, carrying
// row k's values; a column the time series lacks stays empty.
struct Samples {
  std::vector<double> c, w, dg, rate, sig, pxy, pres;  // strain, Δt, Δγ, Δγ/Δt, σ_xy, particle σ_xy, P
  std::vector<double> rate_col, z, z_net, contacts, overlap, slide, roll;
  bool have_particle = false;
};

Samples steady_samples(const TimeSeries& ts, std::size_t k0) {
  Samples s;
  s.have_particle = !ts.particle_xy.empty() && !ts.sigma_xx.empty() && !ts.sigma_yy.empty();
  for (std::size_t k = k0; k + 1 < ts.rows(); ++k) {
    const double wk = ts.time[k + 1] - ts.time[k];
    const double dgk = ts.strain[k + 1] - ts.strain[k];
    s.c.push_back(ts.strain[k]);
    s.w.push_back(wk);
    s.dg.push_back(dgk);
    s.rate.push_back(wk > 0 ? dgk / wk : 0.0);
    s.sig.push_back(at(ts.stress_xy, k));
    if (s.have_particle) {
      s.pxy.push_back(ts.particle_xy[k]);
      s.pres.push_back(-0.5 * (ts.sigma_xx[k] + ts.sigma_yy[k]));
    }
    s.rate_col.push_back(at(ts.shear_rate, k));
    if (!ts.z.empty()) s.z.push_back(ts.z[k]);
    if (!ts.z_net.empty()) s.z_net.push_back(ts.z_net[k]);
    if (!ts.contacts.empty()) s.contacts.push_back(ts.contacts[k]);
    if (!ts.overlap_mean.empty()) s.overlap.push_back(ts.overlap_mean[k]);
    if (!ts.sliding_capped.empty()) s.slide.push_back(ts.sliding_capped[k]);
    if (!ts.rolling_capped.empty()) s.roll.push_back(ts.rolling_capped[k]);
  }
  return s;
}

// ⟨γ̇⟩ = Δγ/Δt with its block error from Σ_b Δγ / Σ_b Δt, and the spread of the recorded rate.
void rate_estimates(const Samples& s, int blocks, Rheology& r) {
  const std::size_t m = s.c.size();
  const std::vector<double> ones(m, 1.0);
  const BlockEstimate rate_blocks = block_ratio(s.c, ones, s.dg, s.w, blocks);
  r.mean_rate = r.time_span > 0 ? (r.strain_end - r.strain_start) / r.time_span : kNaN;
  r.mean_rate_err = rate_blocks.error;
  const double mean_col = weighted_mean(s.w, s.rate_col);
  if (std::isfinite(mean_col)) {
    double ss = 0, sw = 0;
    for (std::size_t k = 0; k < m; ++k) {
      ss += s.w[k] * (s.rate_col[k] - mean_col) * (s.rate_col[k] - mean_col);
      sw += s.w[k];
    }
    r.std_rate = std::sqrt(ss / sw);
  }
}

// The time averages of the contact network.
void contact_estimates(const TimeSeries& ts, std::size_t k0, const Samples& s, int blocks, Rheology& r) {
  r.z = weighted_mean(s.w, s.z);
  r.z_net = weighted_mean(s.w, s.z_net);
  if (!s.z_net.empty()) r.z_net_err = block_ratio(s.c, s.w, s.z_net, {}, blocks).error;
  r.contacts = weighted_mean(s.w, s.contacts);
  r.overlap_mean = weighted_mean(s.w, s.overlap);
  if (!ts.overlap_max.empty()) {
    r.overlap_max = 0;
    for (std::size_t k = k0; k < ts.rows(); ++k) r.overlap_max = std::max(r.overlap_max, ts.overlap_max[k]);
  }
  if (!s.contacts.empty() && r.contacts > 0) {
    if (!s.slide.empty()) r.sliding_capped = weighted_mean(s.w, s.slide) / r.contacts;
    if (!s.roll.empty()) r.rolling_capped = weighted_mean(s.w, s.roll) / r.contacts;
  }
}

}  // namespace

Rheology steady_rheology(const TimeSeries& ts, double from_strain, int blocks) {
  Rheology r;
  const std::size_t n = ts.rows();
  if (ts.time.size() != n || n < 2) return r;
  std::size_t k0 = 0;
  while (k0 < n && !(ts.strain[k0] >= from_strain)) ++k0;
  if (k0 + 1 >= n) return r;

  const Samples s = steady_samples(ts, k0);
  r.intervals = static_cast<int>(s.c.size());
  r.strain_start = ts.strain[k0];
  r.strain_end = ts.strain[n - 1];
  r.time_span = ts.time[n - 1] - ts.time[k0];
  rate_estimates(s, blocks, r);

  // η_r = ⟨σ_xy⟩/(η0 ℓ_z ⟨γ̇⟩) = Σ w σ̃ / Σ Δγ (σ in σ0 = η0 ℓ_z/t0), per block the same.
  r.stress_xy = weighted_mean(s.w, s.sig);
  r.eta_blocks = block_ratio(s.c, s.w, s.sig, s.rate, blocks);
  r.eta_r = r.eta_blocks.value;
  r.eta_r_err = r.eta_blocks.error;

  if (s.have_particle) {
    r.particle_xy = weighted_mean(s.w, s.pxy);
    r.pressure = weighted_mean(s.w, s.pres);
    r.mu_blocks = block_ratio(s.c, s.w, s.pxy, s.pres, blocks);
    r.mu = r.mu_blocks.value;
    r.mu_err = r.mu_blocks.error;
  }
  contact_estimates(ts, k0, s, blocks, r);
  return r;
}

FlowState classify_flow(const std::string& file_state, const std::string& file_message,
                        const TimeSeries& ts, double jam_rate) {
  FlowState f;
  if (file_state == "jammed") {
    f.state = "jammed";
    f.jammed = true;
    f.reason = file_message.empty() ? "the run file's state is 'jammed'" : file_message;
    return f;
  }
  const std::size_t n = ts.rows();
  if (n >= 2 && ts.time.size() == n) {
    const double t0 = ts.time.front(), t1 = ts.time.back();
    const double tq = t0 + 0.75 * (t1 - t0);
    std::size_t kq = 0;
    while (kq + 1 < n && ts.time[kq] < tq) ++kq;
    const double dt = t1 - ts.time[kq], dg = ts.strain.back() - ts.strain[kq];
    if (dt > 0 && std::abs(dg) < jam_rate * dt) {
      f.state = "jammed";
      f.jammed = true;
      f.reason = "the strain advanced by " + std::to_string(dg) + " over the last quarter of the run's time (" +
                 std::to_string(dt) + " t0): rate below jam_rate = " + std::to_string(jam_rate);
      return f;
    }
  }
  if (file_state == "completed") f.state = "flowing";
  else if (file_state.empty()) f.state = "unknown";
  else f.state = file_state;  // failed | running | packing
  if (n < 2 && f.state == "flowing") f.state = "empty";
  f.reason = file_message;
  return f;
}

}  // namespace thicken
