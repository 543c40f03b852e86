// Cross-run analysis of a sweep (docs/analysis.md
// §11–§16): runs grouped by surface condition, σ̃ and φ and averaged over seeds; η_r(φ) with
// Maron–Pierce fits giving φ_m(σ̃); flow curves with their classification; quantities at
// matched Δφ = φ − φ_m(σ̃); the (σ̃, φ) state diagram. Pure functions: no HDF5, PETSc or MPI.
#pragma once
#include "thicken/analysis.hpp"
#include <map>
#include <string>
#include <vector>

namespace thicken {

// ---------------------------------------------------------------------------------------
// Inputs: one analysed run.

struct Measured {
  double value = kNaN, err = kNaN;
};

// The per-run quantities a sweep averages and compares, in output order. Each has a value
// and (where the analysis gives one) an error: eta_r, shear_rate (⟨γ̇⟩ t0), z_net,
// C_omega_contact, T_g, T_rot, T_ratio, mu_macro, phi_measured.
const std::vector<std::string>& sweep_quantities();

struct SweepRun {
  std::string file, surface;  // surface: surface_label() of the run's parameters
  double stress = kNaN, phi = kNaN, seed = kNaN, N = kNaN;
  std::string state;          // the analysis state (flowing, jammed, failed, ...)
  bool jammed = false;
  double rate_std = kNaN;     // standard deviation of γ̇ over time in the steady window
  std::map<std::string, Measured> q;  // sweep_quantities() by name
};

// A label for the surface condition from the run's friction parameters, without commas:
// "mu_r=0.3" (μ_s = 1 is not named, another μ_s is: "mu_s=0.5 mu_r=0.3"), "textured" for the
// study's texture (sin4 rolling friction, peak 1, min rule), otherwise with the texture named:
// "mu_r=sin4 peak=1 rule=geometric" (the rule only matters, and is only named, when a texture
// is on). Numbers in %g.
std::string surface_label(double mu_s, const std::string& mu_s_texture, double mu_r,
                          const std::string& mu_r_texture, const std::string& friction_rule,
                          double texture_peak);

// ---------------------------------------------------------------------------------------
// Averages over seeds.

struct SeedAverage {
  double mean = kNaN;  // arithmetic mean over the runs with a finite value
  double err = kNaN;   // max(between-seed s/√n (n ≥ 2), √(Σ err_i²)/n (all err_i finite))
  double std = kNaN;   // between-seed sample standard deviation s (n ≥ 2)
  int n = 0;
};
SeedAverage seed_average(const std::vector<Measured>& runs);

// Pooled standard deviation of γ̇ over the time samples of several equally weighted runs:
// √((1/n) Σ (std_i² + (mean_i − mean)²)). NaN when no run has both numbers.
double pooled_std(const std::vector<double>& means, const std::vector<double>& stds);

// ---------------------------------------------------------------------------------------
// Maron–Pierce fit: η_r = C (1 − φ/φ_m)^(−α), weighted least squares on ln η_r.

struct MaronPierceOptions {
  bool free_alpha = true;  // fit α (needs at least min_free points), else α = alpha
  double alpha = 2.0;      // the fixed exponent (and the fallback when too few points)
  int min_free = 3;        // fewest points for a free α
  int bootstrap = 200;     // parametric bootstrap resamples for phi_m_err_boot (0: none)
  unsigned seed = 12345;   // of the bootstrap
};

struct MaronPierceFit {
  bool ok = false;
  std::string form;     // "free alpha" or "alpha=<value>"
  std::string message;  // why not ok, or a note
  int n = 0, dof = 0;
  double phi_m = kNaN, phi_m_err = kNaN, alpha = kNaN, alpha_err = kNaN, C = kNaN, C_err = kNaN;
  double chi2 = kNaN;            // Σ ((ln η_i − ln f_i)/s_i)²
  double scale = 1;              // factor applied to the covariance: max(1, χ²/dof) (dof > 0)
  double phi_m_err_boot = kNaN;  // std of φ_m over parametric bootstrap resamples
  std::vector<double> phi_used;  // the φ of the points fitted, ascending
};

double maron_pierce(double phi, double phi_m, double alpha, double C);

// Points with a finite η > 0 are used; s_i = err_i/η_i (relative error = error of ln η).
// If any used point lacks a finite positive error, every point gets s_i = 1 and the
// covariance is scaled by χ²/dof (dof must be > 0). φ_m is searched in (max φ_i, max φ_i + 1]
// by profiling χ² over φ_m (ln C and α are linear there); a minimum at the upper end
// (no divergence) or α ≤ 0 is reported as not ok.
MaronPierceFit fit_maron_pierce(const std::vector<double>& phi, const std::vector<double>& eta,
                                const std::vector<double>& eta_err, const MaronPierceOptions& o);

// ---------------------------------------------------------------------------------------
// Flow curves and their classification at fixed φ.

struct FlowCurvePoint {
  double stress = kNaN;
  double eta = kNaN, eta_err = kNaN;  // seed-averaged η_r of the flowing runs
  bool flowing = false;               // at least one run flows with a finite η_r
  bool jammed = false;                // every run jammed
};

struct FlowClass {
  // newtonian | thinning | CST | DST | jammed | undetermined (docs/analysis.md §13)
  std::string cls;
  std::string reason;
  int flowing = 0, jammed = 0;
  double max_slope = kNaN, min_slope = kNaN;  // of ln η_r versus ln σ̃ between neighbours
  double jam_stress = kNaN;                   // lowest jammed σ̃ above a flowing one
  // Slopes between consecutive flowing stresses (ascending σ̃): s = Δ ln η / Δ ln σ̃ with its
  // error from the η errors, and d ln γ̇ / d ln σ̃ = 1 − s.
  std::vector<double> stress_lo, stress_hi, slope, slope_err;
};

// tol: |s| < tol is Newtonian (default 0.1). DST when some s ≥ 1 (the flow curve γ̇(σ̃)
// does not increase there) or when a flowing stress is followed by a higher one where every
// run jammed (γ̇ falls to 0); otherwise CST if max s ≥ tol, thinning if min s ≤ −tol,
// else newtonian. jammed when every stress jammed; undetermined with fewer than two
// flowing stresses and no jam above them.
FlowClass classify_flow_curve(std::vector<FlowCurvePoint> points, double tol);

// ---------------------------------------------------------------------------------------
// Interpolation at matched Δφ.

// Linear interpolation of y(x) at xq between the neighbouring points of x (strictly
// increasing after sorting; non-finite y are dropped first), error in quadrature
// √(w² e_a² + (1 − w)² e_b²) for independent points. NaN outside [x_min, x_max]: no
// extrapolation.
Measured interpolate_linear(const std::vector<double>& x, const std::vector<double>& y,
                            const std::vector<double>& err, double xq);

// Multiples of step in [lo, hi] (rounded to steps, so grids of different curves coincide).
std::vector<double> aligned_grid(double lo, double hi, double step);

// ---------------------------------------------------------------------------------------
// The whole sweep.

struct SweepOptions {
  MaronPierceOptions fit;
  double newtonian_tol = 0.1;
  double dphi_step = 0.01;
};

// One (surface, σ̃, φ) group.
struct SweepPoint {
  std::string surface;
  double stress = kNaN, phi = kNaN;
  int runs = 0, flowing = 0, jammed = 0;
  std::string state;   // flowing (every run), jammed (every run), mixed, or none (no run flows or jams)
  bool in_fit = false; // a flowing point with finite η_r and error
  std::map<std::string, SeedAverage> q;  // sweep_quantities() over the flowing runs
  double rate_std = kNaN;                // pooled std of γ̇ over time (flowing runs)
  double dphi = kNaN, dphi_err = kNaN;   // φ − φ_m(σ̃) and φ_m's error
  std::string flow_class;                // the class of its flow curve (same surface, φ)
};

struct SweepFit {
  std::string surface;
  double stress = kNaN;
  MaronPierceFit fit;
  // The lowest φ at this σ̃ where every run jammed (NaN if none): a fitted φ_m above it is
  // noted in fit.message (the fit uses flowing points only and does not know it).
  double phi_jammed = kNaN;
};

struct SweepCurve {
  std::string surface;
  double phi = kNaN;
  FlowClass cls;
};

// Interpolated quantities of one (surface, σ̃) at one grid Δφ.
struct MatchedRow {
  std::string surface;
  double stress = kNaN, dphi = kNaN, phi = kNaN;
  std::map<std::string, Measured> q;
};

struct SweepResults {
  SweepOptions options;
  std::vector<SweepRun> runs;
  std::vector<SweepPoint> points;  // by surface, σ̃, φ
  std::vector<SweepFit> fits;      // by surface, σ̃
  std::vector<SweepCurve> curves;  // by surface, φ
  std::vector<MatchedRow> matched; // by surface, σ̃, Δφ
  std::vector<std::string> surfaces;
};

// Groups runs whose σ̃ and φ agree to 6 significant digits; only flowing and jammed runs
// enter (others should be left out by the caller or are counted in `runs` only).
SweepResults analyse_sweep(const std::vector<SweepRun>& runs, const SweepOptions& o);

}  // namespace thicken
