// The per-run analysis: per-snapshot statistics, their packing for reductions, and the
// derived results (docs/analysis.md).
#include "thicken/analysis.hpp"
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace thicken {

namespace {

double friction_upper(Texture t, double mu, double peak) {
  if (t == Texture::sin4) return peak > 0 ? peak : 1.0;
  return std::max(1.0, mu);
}

void pack_hist(std::vector<double>& out, const Histogram& h) {
  out.insert(out.end(), h.counts.begin(), h.counts.end());
  out.push_back(h.below);
  out.push_back(h.above);
  out.push_back(h.invalid);
}

void unpack_hist(const std::vector<double>& in, std::size_t& k, Histogram& h) {
  for (double& c : h.counts) c = in[k++];
  h.below = in[k++];
  h.above = in[k++];
  h.invalid = in[k++];
}

double stderr_of(const std::vector<double>& x) {
  const std::size_t n = x.size();
  if (n < 2) return kNaN;
  double m = 0;
  for (double v : x) m += v;
  m /= n;
  double ss = 0;
  for (double v : x) ss += (v - m) * (v - m);
  return std::sqrt(ss / (n - 1) / n);
}

FrictionStatistics friction_statistics(const Histogram& h, double sum, Texture t, double mu, double peak,
                                       FrictionRule rule) {
  FrictionStatistics f;
  f.texture = t;
  f.hist = h;
  f.contacts = h.total();
  f.mean = f.contacts > 0 ? sum / f.contacts : kNaN;
  if (t == Texture::sin4) {
    f.predicted = random_pairing_density(rule, peak, h);
    f.predicted_mean = random_pairing_mean(rule) * peak;
  } else {
    f.predicted.assign(h.bins(), kNaN);
    f.predicted_mean = mu;
  }
  return f;
}

}  // namespace

AnalysisSetup make_setup(const AnalysisOptions& o, const RunInfo& run) {
  if (o.blocks < 1) throw std::invalid_argument("-blocks must be >= 1");
  if (!(o.omega_max > 0)) throw std::invalid_argument("-omega_max must be > 0");
  if (o.omega_bins < 1) throw std::invalid_argument("-omega_bins must be >= 1");
  if (o.mu_bins < 1) throw std::invalid_argument("-mu_bins must be >= 1");
  if (o.corr_bins < 0) throw std::invalid_argument("-corr_bins must be >= 0 (0: width 0.1 a_s)");
  if (!(o.corr_range > run.h_r)) throw std::invalid_argument("-corr_range must exceed h_r");
  AnalysisSetup s;
  s.options = o;
  s.run = run;
  const int uniform = o.corr_bins > 0 ? o.corr_bins : std::max(1, static_cast<int>(std::lround(o.corr_range / 0.1)));
  s.options.corr_bins = uniform;
  s.gaps = GapBins(run.h_r, o.corr_range, uniform);
  s.omega_layout = Histogram(-o.omega_max, o.omega_max, o.omega_bins);
  s.mu_r_layout = Histogram(0, friction_upper(run.mu_r_texture, run.mu_r, run.texture_peak), o.mu_bins);
  s.mu_s_layout = Histogram(0, friction_upper(run.mu_s_texture, run.mu_s, run.texture_peak), o.mu_bins);
  return s;
}

bool steady_snapshot(double strain, double shear_rate, double from_strain) {
  return strain >= from_strain && std::isfinite(shear_rate) && shear_rate > 0;
}

void SnapshotStatistics::merge(const SnapshotStatistics& o) {
  index = -1;
  strain = shear_rate = kNaN;
  particles += o.particles;
  contacts += o.contacts;
  area += o.area;
  particle_area += o.particle_area;
  pairs.merge(o.pairs);
  omega.merge(o.omega);
  mu_r.merge(o.mu_r);
  mu_s.merge(o.mu_s);
  sum_mu_r += o.sum_mu_r;
  sum_mu_s += o.sum_mu_s;
}

std::vector<double> SnapshotStatistics::pack() const {
  std::vector<double> out = {index, strain, shear_rate, particles, contacts, area, particle_area,
                             pairs.particles, pairs.sum_vx2, pairs.sum_vy2, pairs.sum_w2, sum_mu_r, sum_mu_s};
  for (const auto* v : {&pairs.pairs, &pairs.pairs_ss, &pairs.pairs_sl, &pairs.pairs_ll, &pairs.ideal_ss,
                        &pairs.ideal_sl, &pairs.ideal_ll, &pairs.vxvx, &pairs.vyvy, &pairs.ww})
    out.insert(out.end(), v->begin(), v->end());
  pack_hist(out, omega);
  pack_hist(out, mu_r);
  pack_hist(out, mu_s);
  return out;
}

void SnapshotStatistics::unpack(const std::vector<double>& in, std::size_t offset) {
  if (in.size() < offset + packed_size()) throw std::invalid_argument("snapshot statistics: short array");
  std::size_t k = offset;
  for (double* x : {&index, &strain, &shear_rate, &particles, &contacts, &area, &particle_area, &pairs.particles,
                    &pairs.sum_vx2, &pairs.sum_vy2, &pairs.sum_w2, &sum_mu_r, &sum_mu_s})
    *x = in[k++];
  for (auto* v : {&pairs.pairs, &pairs.pairs_ss, &pairs.pairs_sl, &pairs.pairs_ll, &pairs.ideal_ss,
                  &pairs.ideal_sl, &pairs.ideal_ll, &pairs.vxvx, &pairs.vyvy, &pairs.ww})
    for (double& x : *v) x = in[k++];
  unpack_hist(in, k, omega);
  unpack_hist(in, k, mu_r);
  unpack_hist(in, k, mu_s);
}

std::size_t SnapshotStatistics::packed_size() const {
  return 13 + 10 * pairs.pairs.size() + omega.counts.size() + mu_r.counts.size() + mu_s.counts.size() + 9;
}

SnapshotStatistics empty_statistics(const AnalysisSetup& setup) {
  SnapshotStatistics s;
  s.pairs = PairStatistics(setup.gaps);
  s.omega = setup.omega_layout;
  s.mu_r = setup.mu_r_layout;
  s.mu_s = setup.mu_s_layout;
  return s;
}

SnapshotStatistics analyse_snapshot(const Snapshot& snap, const AnalysisSetup& setup) {
  SnapshotStatistics s = empty_statistics(setup);
  const std::size_t n = snap.pos.size();
  if (snap.vel.size() != n || snap.radius.size() != n || snap.omega.size() != n)
    throw std::invalid_argument("snapshot " + std::to_string(snap.index) + ": particle arrays differ in size");
  s.index = snap.index;
  s.strain = snap.strain;
  s.shear_rate = snap.shear_rate;
  s.particles = double(n);
  s.contacts = double(snap.contact_mu_r.size());
  s.area = snap.Lx * snap.Ly;
  for (double a : snap.radius) s.particle_area += kPi * a * a;
  const Box box = snap.box();
  const NonAffine v = non_affine(box, snap.pos, snap.vel, snap.omega, snap.shear_rate, setup.run.a_small);
  const std::vector<int> species = classify_species(snap.radius, setup.run.a_small, setup.run.a_large);
  accumulate_configuration(s.pairs, box, snap.pos, snap.radius, species, v);
  for (double w : v.wn) s.omega.add(w);
  for (double m : snap.contact_mu_r) {
    s.mu_r.add(m);
    if (!std::isnan(m)) s.sum_mu_r += m;
  }
  for (double m : snap.contact_mu_s) {
    s.mu_s.add(m);
    if (!std::isnan(m)) s.sum_mu_s += m;
  }
  return s;
}

AnalysisResults finish_analysis(const AnalysisSetup& setup, const TimeSeries& ts, int snapshots_total,
                                const std::vector<SnapshotStatistics>& per_snapshot) {
  AnalysisResults r;
  r.setup = setup;
  const RunInfo& run = setup.run;
  r.flow = classify_flow(run.state, run.state_message, ts, run.jam_rate);
  r.rheology = steady_rheology(ts, setup.options.from_strain, setup.options.blocks);
  r.snapshots_total = snapshots_total;

  SnapshotStatistics total = empty_statistics(setup);
  std::vector<double> tg, trot;
  for (const SnapshotStatistics& s : per_snapshot) {
    total.merge(s);
    const double np = s.pairs.particles;
    SnapshotRecord rec{static_cast<int>(s.index), s.strain, s.shear_rate, s.particles, s.contacts,
                       np > 0 ? 0.5 * (s.pairs.sum_vx2 + s.pairs.sum_vy2) / np : kNaN,
                       np > 0 ? s.pairs.sum_w2 / np : kNaN};
    r.snapshots.push_back(rec);
    tg.push_back(rec.T_g);
    trot.push_back(rec.T_rot);
  }
  if (total.area > 0) r.phi = total.particle_area / total.area;
  const PairStatistics& p = total.pairs;
  if (p.particles > 0) {
    r.T_g = 0.5 * (p.sum_vx2 + p.sum_vy2) / p.particles;
    r.T_rot = p.sum_w2 / p.particles;
    r.T_ratio = r.T_rot > 0 ? r.T_g / r.T_rot : kNaN;
  }
  r.T_g_err = stderr_of(tg);
  r.T_rot_err = stderr_of(trot);
  r.omega_pdf = total.omega;
  r.corr = correlations(p);
  r.C_w_contact = r.corr.C_w.front();
  r.C_vx_contact = r.corr.C_vx.front();
  r.C_vy_contact = r.corr.C_vy.front();
  r.mu_r = friction_statistics(total.mu_r, total.sum_mu_r, run.mu_r_texture, run.mu_r, run.texture_peak,
                               run.friction_rule);
  r.mu_s = friction_statistics(total.mu_s, total.sum_mu_s, run.mu_s_texture, run.mu_s, run.texture_peak,
                               run.friction_rule);
  return r;
}

}  // namespace thicken
