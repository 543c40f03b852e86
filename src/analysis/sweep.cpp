// Cross-run analysis of a sweep: seed averages, Maron–Pierce fits, flow-curve
// classification, interpolation at matched Δφ (include/analysis/thicken/sweep.hpp, docs/analysis.md).
#include "thicken/sweep.hpp"
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <random>
#include <tuple>

namespace thicken {

namespace {

bool finite(double v) { return std::isfinite(v); }

std::string g_format(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// σ̃ and φ as grouping keys: 6 significant digits.
double key6(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return std::strtod(buf, nullptr);
}

// ---- Maron–Pierce ----------------------------------------------------------------------

struct Profile {
  double chi2 = std::numeric_limits<double>::infinity(), lnC = kNaN, alpha = kNaN;
};

// With φ_m fixed the model ln η = ln C + α u, u = −ln(1 − φ/φ_m), is linear: closed-form
// weighted least squares for (ln C, α), or for ln C alone when α is fixed.
Profile profile(const std::vector<double>& phi, const std::vector<double>& y, const std::vector<double>& s,
                double phi_m, bool free_alpha, double alpha0) {
  Profile p;
  double S = 0, Su = 0, Sy = 0, Suu = 0, Suy = 0;
  std::vector<double> u(phi.size());
  for (std::size_t i = 0; i < phi.size(); ++i) {
    u[i] = -std::log1p(-phi[i] / phi_m);
    const double w = 1 / (s[i] * s[i]);
    S += w;
    Su += w * u[i];
    Sy += w * y[i];
    Suu += w * u[i] * u[i];
    Suy += w * u[i] * y[i];
  }
  if (free_alpha) {
    const double D = S * Suu - Su * Su;
    if (!(D > 1e-300 * S * Suu)) return p;
    p.alpha = (S * Suy - Su * Sy) / D;
    p.lnC = (Sy - p.alpha * Su) / S;
  } else {
    p.alpha = alpha0;
    p.lnC = (Sy - alpha0 * Su) / S;
  }
  p.chi2 = 0;
  for (std::size_t i = 0; i < phi.size(); ++i) {
    const double r = (y[i] - p.lnC - p.alpha * u[i]) / s[i];
    p.chi2 += r * r;
  }
  return p;
}

struct Solution {
  bool ok = false;
  std::string message;
  double phi_m = kNaN;
  Profile p;
};

// φ_m = φ_max + d: a log grid of d on [1e-7, 1], then golden section (in ln d) around the
// best grid point.
Solution solve(const std::vector<double>& phi, const std::vector<double>& y, const std::vector<double>& s,
               bool free_alpha, double alpha0) {
  Solution sol;
  const double phi_max = *std::max_element(phi.begin(), phi.end());
  const int grid = 281;
  const double lo = std::log(1e-7), hi = 0.0;
  auto chi2_at = [&](double lnd) { return profile(phi, y, s, phi_max + std::exp(lnd), free_alpha, alpha0).chi2; };
  int best = 0;
  double best_chi2 = std::numeric_limits<double>::infinity();
  for (int k = 0; k < grid; ++k) {
    const double c = chi2_at(lo + (hi - lo) * k / (grid - 1));
    if (c < best_chi2) {
      best_chi2 = c;
      best = k;
    }
  }
  if (!finite(best_chi2)) {
    sol.message = "degenerate points (no fit possible)";
    return sol;
  }
  if (best == grid - 1) {
    sol.message = "no divergence: chi2 keeps falling as phi_m - max(phi) grows beyond 1";
    return sol;
  }
  double a = lo + (hi - lo) * std::max(0, best - 1) / (grid - 1);
  double b = lo + (hi - lo) * std::min(grid - 1, best + 1) / (grid - 1);
  if (best == 0) a = lo - 5;  // φ_m very close to the densest point
  const double g = 0.5 * (std::sqrt(5.0) - 1);
  double x1 = b - g * (b - a), x2 = a + g * (b - a), f1 = chi2_at(x1), f2 = chi2_at(x2);
  for (int it = 0; it < 100 && b - a > 1e-12; ++it) {
    if (f1 < f2) {
      b = x2;
      x2 = x1;
      f2 = f1;
      x1 = b - g * (b - a);
      f1 = chi2_at(x1);
    } else {
      a = x1;
      x1 = x2;
      f1 = f2;
      x2 = a + g * (b - a);
      f2 = chi2_at(x2);
    }
  }
  sol.phi_m = phi_max + std::exp(0.5 * (a + b));
  sol.p = profile(phi, y, s, sol.phi_m, free_alpha, alpha0);
  if (free_alpha && !(sol.p.alpha > 0)) {
    sol.message = "fitted alpha " + g_format(sol.p.alpha) + " <= 0";
    return sol;
  }
  sol.ok = true;
  return sol;
}

// Covariance of (ln C, [α,] φ_m) from the Gauss–Newton matrix JᵀJ of the residuals
// (ln η_i − ln f_i)/s_i.
Eigen::MatrixXd covariance(const std::vector<double>& phi, const std::vector<double>& s, bool free_alpha,
                           double phi_m, double alpha, bool* ok) {
  const int np = free_alpha ? 3 : 2;
  Eigen::MatrixXd J(phi.size(), np);
  for (std::size_t i = 0; i < phi.size(); ++i) {
    int c = 0;
    J(i, c++) = 1 / s[i];
    if (free_alpha) J(i, c++) = -std::log1p(-phi[i] / phi_m) / s[i];
    J(i, c++) = -alpha * phi[i] / (phi_m * (phi_m - phi[i])) / s[i];
  }
  const Eigen::MatrixXd F = J.transpose() * J;
  Eigen::FullPivLU<Eigen::MatrixXd> lu(F);
  *ok = lu.isInvertible();
  if (!*ok) return Eigen::MatrixXd::Constant(np, np, kNaN);
  return lu.inverse();
}

MaronPierceFit fit_form(const std::vector<double>& phi, const std::vector<double>& y, std::vector<double> s,
                        bool free_alpha, double alpha0, bool errors_known) {
  MaronPierceFit f;
  f.n = static_cast<int>(phi.size());
  f.dof = f.n - (free_alpha ? 3 : 2);
  f.form = free_alpha ? "free alpha" : "alpha=" + g_format(alpha0);
  const Solution sol = solve(phi, y, s, free_alpha, alpha0);
  if (!sol.ok) {
    f.message = sol.message;
    return f;
  }
  f.ok = true;
  f.phi_m = sol.phi_m;
  f.alpha = sol.p.alpha;
  f.C = std::exp(sol.p.lnC);
  f.chi2 = sol.p.chi2;
  if (errors_known) f.scale = f.dof > 0 ? std::max(1.0, f.chi2 / f.dof) : 1.0;
  else f.scale = f.dof > 0 ? f.chi2 / f.dof : kNaN;
  bool inv = false;
  const Eigen::MatrixXd cov = covariance(phi, s, free_alpha, f.phi_m, f.alpha, &inv) * f.scale;
  if (inv && finite(f.scale)) {
    f.C_err = f.C * std::sqrt(cov(0, 0));
    if (free_alpha) f.alpha_err = std::sqrt(cov(1, 1));
    else f.alpha_err = 0;
    f.phi_m_err = std::sqrt(cov(cov.rows() - 1, cov.rows() - 1));
  } else {
    f.message = inv ? "errors unknown and no degree of freedom: no uncertainty" : "singular covariance";
  }
  return f;
}

}  // namespace

// ---------------------------------------------------------------------------------------

const std::vector<std::string>& sweep_quantities() {
  static const std::vector<std::string> q = {"eta_r", "shear_rate", "z_net",    "C_omega_contact", "T_g",
                                             "T_rot", "T_ratio",    "mu_macro", "phi_measured"};
  return q;
}

std::string surface_label(double mu_s, const std::string& mu_s_texture, double mu_r,
                          const std::string& mu_r_texture, const std::string& friction_rule,
                          double texture_peak) {
  const bool ts = !mu_s_texture.empty() && mu_s_texture != "none";
  const bool tr = !mu_r_texture.empty() && mu_r_texture != "none";
  // μ_s = 1 (the study's) is not named; the study's texture (sin4, peak 1, min rule) is "textured".
  std::string label = ts ? "mu_s=" + mu_s_texture : mu_s != 1 ? "mu_s=" + g_format(mu_s) : "";
  if (!ts && tr && mu_r_texture == "sin4" && texture_peak == 1 && friction_rule == "min")
    return label + (label.empty() ? "" : " ") + "textured";
  label += (label.empty() ? "mu_r=" : " mu_r=") + (tr ? mu_r_texture : g_format(mu_r));
  if (ts || tr) label += " peak=" + g_format(texture_peak) + " rule=" + friction_rule;
  return label;
}

SeedAverage seed_average(const std::vector<Measured>& runs) {
  SeedAverage a;
  double sum = 0, err2 = 0;
  bool errs = true;
  std::vector<double> v;
  for (const Measured& m : runs) {
    if (!finite(m.value)) continue;
    v.push_back(m.value);
    sum += m.value;
    if (finite(m.err)) err2 += m.err * m.err;
    else errs = false;
  }
  a.n = static_cast<int>(v.size());
  if (a.n == 0) return a;
  a.mean = sum / a.n;
  double between = kNaN;
  if (a.n >= 2) {
    double ss = 0;
    for (double x : v) ss += (x - a.mean) * (x - a.mean);
    a.std = std::sqrt(ss / (a.n - 1));
    between = a.std / std::sqrt(double(a.n));
  }
  const double within = errs ? std::sqrt(err2) / a.n : kNaN;
  a.err = std::fmax(between, within);  // fmax ignores a NaN argument
  return a;
}

double pooled_std(const std::vector<double>& means, const std::vector<double>& stds) {
  std::vector<std::pair<double, double>> ok;
  for (std::size_t k = 0; k < means.size() && k < stds.size(); ++k)
    if (finite(means[k]) && finite(stds[k])) ok.emplace_back(means[k], stds[k]);
  if (ok.empty()) return kNaN;
  double m = 0;
  for (const auto& p : ok) m += p.first;
  m /= ok.size();
  double v = 0;
  for (const auto& p : ok) v += p.second * p.second + (p.first - m) * (p.first - m);
  return std::sqrt(v / ok.size());
}

double maron_pierce(double phi, double phi_m, double alpha, double C) {
  return phi < phi_m ? C * std::pow(1 - phi / phi_m, -alpha) : kNaN;
}

MaronPierceFit fit_maron_pierce(const std::vector<double>& phi_in, const std::vector<double>& eta,
                                const std::vector<double>& eta_err, const MaronPierceOptions& o) {
  std::vector<std::tuple<double, double, double>> pts;
  for (std::size_t i = 0; i < phi_in.size(); ++i)
    if (finite(phi_in[i]) && finite(eta[i]) && eta[i] > 0)
      pts.emplace_back(phi_in[i], std::log(eta[i]), i < eta_err.size() ? eta_err[i] / eta[i] : kNaN);
  std::sort(pts.begin(), pts.end());
  std::vector<double> phi, y, s;
  bool known = true;
  for (const auto& [p, l, e] : pts) {
    phi.push_back(p);
    y.push_back(l);
    s.push_back(e);
    known = known && finite(e) && e > 0;
  }
  if (!known) std::fill(s.begin(), s.end(), 1.0);
  MaronPierceFit f;
  const bool free_alpha = o.free_alpha && static_cast<int>(phi.size()) >= std::max(3, o.min_free);
  if (phi.size() < 2) {
    f.n = static_cast<int>(phi.size());
    f.phi_used = phi;
    f.form = "alpha=" + g_format(o.alpha);
    f.message = "fewer than 2 flowing points";
    return f;
  }
  f = fit_form(phi, y, s, free_alpha, o.alpha, known);
  if (!f.ok && free_alpha) {
    const std::string why = f.message;
    f = fit_form(phi, y, s, false, o.alpha, known);
    f.message = "free-alpha fit failed (" + why + "); alpha fixed" + (f.message.empty() ? "" : ": " + f.message);
  } else if (o.free_alpha && !free_alpha) {
    f.message = "fewer than " + std::to_string(std::max(3, o.min_free)) + " points: alpha fixed";
  }
  if (!known) f.message += std::string(f.message.empty() ? "" : "; ") + "no error bars: unit weights";
  f.phi_used = phi;
  if (!f.ok || o.bootstrap <= 0) return f;
  // Parametric bootstrap: resample ln η_i around the fitted curve with the point errors
  // (unit weights: the residual scatter √(χ²/dof)).
  const bool free_now = f.form == "free alpha";
  const double noise = known ? 1.0 : std::sqrt(f.scale);
  if (!finite(noise)) return f;
  std::mt19937_64 rng(o.seed);
  std::normal_distribution<double> z(0, 1);
  std::vector<double> got, yb(y.size());
  for (int b = 0; b < o.bootstrap; ++b) {
    for (std::size_t i = 0; i < y.size(); ++i)
      yb[i] = std::log(maron_pierce(phi[i], f.phi_m, f.alpha, f.C)) + noise * s[i] * z(rng);
    const Solution sb = solve(phi, yb, s, free_now, o.alpha);
    if (sb.ok) got.push_back(sb.phi_m);
  }
  if (got.size() >= 10) {
    double m = 0, v = 0;
    for (double x : got) m += x;
    m /= got.size();
    for (double x : got) v += (x - m) * (x - m);
    f.phi_m_err_boot = std::sqrt(v / (got.size() - 1));
  }
  return f;
}

// ---------------------------------------------------------------------------------------

FlowClass classify_flow_curve(std::vector<FlowCurvePoint> points, double tol) {
  std::sort(points.begin(), points.end(),
            [](const FlowCurvePoint& a, const FlowCurvePoint& b) { return a.stress < b.stress; });
  FlowClass c;
  std::vector<const FlowCurvePoint*> flow;
  for (const FlowCurvePoint& p : points) {
    if (p.flowing && finite(p.eta) && p.eta > 0 && p.stress > 0) flow.push_back(&p);
    if (p.jammed) ++c.jammed;
  }
  c.flowing = static_cast<int>(flow.size());
  if (flow.empty()) {
    c.cls = c.jammed > 0 && c.jammed == static_cast<int>(points.size()) ? "jammed" : "undetermined";
    c.reason = c.cls == "jammed" ? "every stress jammed" : "no flowing stress";
    return c;
  }
  for (std::size_t k = 0; k + 1 < flow.size(); ++k) {
    const FlowCurvePoint &a = *flow[k], &b = *flow[k + 1];
    const double dls = std::log(b.stress / a.stress);
    c.stress_lo.push_back(a.stress);
    c.stress_hi.push_back(b.stress);
    c.slope.push_back(std::log(b.eta / a.eta) / dls);
    c.slope_err.push_back(std::hypot(a.eta_err / a.eta, b.eta_err / b.eta) / dls);
  }
  if (!c.slope.empty()) {
    c.max_slope = *std::max_element(c.slope.begin(), c.slope.end());
    c.min_slope = *std::min_element(c.slope.begin(), c.slope.end());
  }
  for (const FlowCurvePoint& p : points)
    if (p.jammed && p.stress > flow.front()->stress && !finite(c.jam_stress)) c.jam_stress = p.stress;
  if (finite(c.max_slope) && c.max_slope >= 1) {
    c.cls = "DST";
    c.reason = "slope of ln eta_r vs ln stress " + g_format(c.max_slope) + " >= 1 (d ln rate / d ln stress <= 0)";
  } else if (finite(c.jam_stress)) {
    c.cls = "DST";
    c.reason = "flows below, jams at stress " + g_format(c.jam_stress) + " (rate falls to 0)";
  } else if (flow.size() < 2) {
    c.cls = "undetermined";
    c.reason = "one flowing stress";
  } else if (c.max_slope >= tol) {
    c.cls = "CST";
    c.reason = "largest slope " + g_format(c.max_slope) + " in [" + g_format(tol) + ", 1)";
  } else if (c.min_slope <= -tol) {
    c.cls = "thinning";
    c.reason = "slopes below " + g_format(tol) + ", smallest " + g_format(c.min_slope);
  } else {
    c.cls = "newtonian";
    c.reason = "|slope| < " + g_format(tol) + " everywhere";
  }
  return c;
}

// ---------------------------------------------------------------------------------------

Measured interpolate_linear(const std::vector<double>& x_in, const std::vector<double>& y_in,
                            const std::vector<double>& e_in, double xq) {
  std::vector<std::tuple<double, double, double>> p;
  for (std::size_t i = 0; i < x_in.size(); ++i)
    if (finite(x_in[i]) && finite(y_in[i])) p.emplace_back(x_in[i], y_in[i], i < e_in.size() ? e_in[i] : kNaN);
  std::sort(p.begin(), p.end());
  Measured m;
  if (p.empty() || !finite(xq) || xq < std::get<0>(p.front()) || xq > std::get<0>(p.back())) return m;
  for (std::size_t k = 0; k < p.size(); ++k) {
    const auto& [xb, yb, eb] = p[k];
    if (xq == xb) return {yb, eb};
    if (xq < xb) {
      const auto& [xa, ya, ea] = p[k - 1];  // k ≥ 1: xq ≥ x_0 and xq ≠ x_0 here
      const double w = (xb - xq) / (xb - xa);
      return {w * ya + (1 - w) * yb, std::sqrt(w * w * ea * ea + (1 - w) * (1 - w) * eb * eb)};
    }
  }
  return m;
}

std::vector<double> aligned_grid(double lo, double hi, double step) {
  std::vector<double> g;
  if (!(step > 0) || !finite(lo) || !finite(hi) || hi < lo) return g;
  const long k0 = static_cast<long>(std::ceil(lo / step - 1e-9)), k1 = static_cast<long>(std::floor(hi / step + 1e-9));
  for (long k = k0; k <= k1; ++k) g.push_back(k * step);
  return g;
}

// ---------------------------------------------------------------------------------------

namespace {

using PointsBy = std::map<std::pair<std::string, double>, std::vector<SweepPoint*>>;

// One point of the state diagram from the seeds of one (surface, σ̃, φ): its flow state and
// the seed averages over the flowing ones.
SweepPoint sweep_point(const std::tuple<std::string, double, double>& key, const std::vector<const SweepRun*>& members) {
  SweepPoint p;
  std::tie(p.surface, p.stress, p.phi) = key;
  p.runs = static_cast<int>(members.size());
  std::vector<const SweepRun*> flowing;
  for (const SweepRun* m : members) {
    if (m->jammed) ++p.jammed;
    else if (m->state == "flowing") flowing.push_back(m);
  }
  p.flowing = static_cast<int>(flowing.size());
  p.state = p.flowing == p.runs ? "flowing" : p.jammed == p.runs ? "jammed" : p.flowing + p.jammed > 0 ? "mixed" : "none";
  std::vector<double> means, stds;
  for (const std::string& name : sweep_quantities()) {
    std::vector<Measured> v;
    for (const SweepRun* m : flowing) {
      auto it = m->q.find(name);
      if (it != m->q.end()) v.push_back(it->second);
    }
    p.q[name] = seed_average(v);
  }
  for (const SweepRun* m : flowing) {
    auto it = m->q.find("shear_rate");
    means.push_back(it == m->q.end() ? kNaN : it->second.value);
    stds.push_back(m->rate_std);
  }
  p.rate_std = pooled_std(means, stds);
  p.in_fit = p.state == "flowing" && finite(p.q["eta_r"].mean) && p.q["eta_r"].mean > 0;
  return p;
}

// The points, one per (surface, σ̃, φ), and the surfaces in order of appearance.
void group_points(SweepResults& r) {
  using Key = std::tuple<std::string, double, double>;
  std::map<Key, std::vector<const SweepRun*>> groups;
  for (const SweepRun& run : r.runs) groups[{run.surface, key6(run.stress), key6(run.phi)}].push_back(&run);
  for (const auto& [key, members] : groups) {
    r.points.push_back(sweep_point(key, members));
    const std::string& surface = r.points.back().surface;
    if (std::find(r.surfaces.begin(), r.surfaces.end(), surface) == r.surfaces.end()) r.surfaces.push_back(surface);
  }
}

// Maron–Pierce per (surface, σ̃); the fitted points get their Δφ = φ − φ_m.
void fit_jamming_points(SweepResults& r, const PointsBy& by_stress, const SweepOptions& o) {
  for (auto& [key, pts] : by_stress) {
    std::vector<double> phi, eta, err;
    for (const SweepPoint* p : pts)
      if (p->in_fit) {
        phi.push_back(p->phi);
        eta.push_back(p->q.at("eta_r").mean);
        err.push_back(p->q.at("eta_r").err);
      }
    SweepFit f;
    f.surface = key.first;
    f.stress = key.second;
    f.fit = fit_maron_pierce(phi, eta, err, o.fit);
    for (const SweepPoint* p : pts)
      if (p->state == "jammed") f.phi_jammed = std::fmin(f.phi_jammed, p->phi);
    if (f.fit.ok && f.fit.phi_m > f.phi_jammed)
      f.fit.message += std::string(f.fit.message.empty() ? "" : "; ") + "phi_m above the lowest jammed phi " +
                       g_format(f.phi_jammed);
    if (f.fit.ok)
      for (SweepPoint* p : pts) {
        p->dphi = p->phi - f.fit.phi_m;
        p->dphi_err = f.fit.phi_m_err;
      }
    r.fits.push_back(f);
  }
}

// The flow curve η_r(σ̃) per (surface, φ), classified; each point gets its curve's class.
void classify_flow_curves(SweepResults& r, const PointsBy& by_phi, const SweepOptions& o) {
  for (auto& [key, pts] : by_phi) {
    std::vector<FlowCurvePoint> fc;
    for (const SweepPoint* p : pts) {
      FlowCurvePoint c;
      c.stress = p->stress;
      c.eta = p->q.at("eta_r").mean;
      c.eta_err = p->q.at("eta_r").err;
      c.flowing = p->flowing > 0 && finite(c.eta);
      c.jammed = p->state == "jammed";
      fc.push_back(c);
    }
    SweepCurve c;
    c.surface = key.first;
    c.phi = key.second;
    c.cls = classify_flow_curve(fc, o.newtonian_tol);
    for (SweepPoint* p : pts) p->flow_class = c.cls.cls;
    r.curves.push_back(c);
  }
}

// The rows of one σ̃ on the Δφ grid, from its fitted points (at least two), interpolated within
// their range only.
void match_stress(SweepResults& r, const std::string& surface, double stress, const std::vector<SweepPoint*>& pts,
                  const std::vector<double>& grid) {
  std::vector<const SweepPoint*> used;
  for (const SweepPoint* p : pts)
    if (p->in_fit && finite(p->dphi)) used.push_back(p);
  if (used.size() < 2) return;
  const double phi_m = used.front()->phi - used.front()->dphi;
  for (double g : grid) {
    MatchedRow row;
    row.surface = surface;
    row.stress = stress;
    row.dphi = g;
    row.phi = g + phi_m;
    bool any = false;
    for (const std::string& name : sweep_quantities()) {
      std::vector<double> x, y, e;
      for (const SweepPoint* p : used) {
        x.push_back(p->dphi);
        y.push_back(p->q.at(name).mean);
        e.push_back(p->q.at(name).err);
      }
      row.q[name] = interpolate_linear(x, y, e, g);
      any = any || finite(row.q[name].value);
    }
    if (any && finite(row.q["eta_r"].value)) r.matched.push_back(row);
  }
}

// Matched Δφ: per surface one grid over the Δφ spanned by its fitted σ̃; each σ̃
// interpolated (linearly in φ, i.e. in Δφ at fixed φ_m) within its own range only.
void match_dphi(SweepResults& r, const PointsBy& by_stress, const SweepOptions& o) {
  for (const std::string& surface : r.surfaces) {
    double lo = kNaN, hi = kNaN;
    for (const auto& [key, pts] : by_stress)
      if (key.first == surface)
        for (const SweepPoint* p : pts)
          if (p->in_fit && finite(p->dphi)) {
            lo = std::fmin(lo, p->dphi);
            hi = std::fmax(hi, p->dphi);
          }
    const std::vector<double> grid = aligned_grid(lo, hi, o.dphi_step);
    for (const auto& [key, pts] : by_stress)
      if (key.first == surface) match_stress(r, surface, key.second, pts, grid);
  }
}

}  // namespace

SweepResults analyse_sweep(const std::vector<SweepRun>& runs, const SweepOptions& o) {
  SweepResults r;
  r.options = o;
  r.runs = runs;
  group_points(r);
  PointsBy by_stress, by_phi;
  for (SweepPoint& p : r.points) {
    by_stress[{p.surface, p.stress}].push_back(&p);
    by_phi[{p.surface, p.phi}].push_back(&p);
  }
  fit_jamming_points(r, by_stress, o);
  classify_flow_curves(r, by_phi, o);
  match_dphi(r, by_stress, o);
  return r;
}

}  // namespace thicken
