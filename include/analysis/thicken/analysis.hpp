// Per-run steady-state analysis (docs/analysis.md):
// rheology with block-averaged error bars, the flow state, non-affine velocities, P(ω'),
// granular temperatures, gap-binned velocity correlations C(h), the pair correlation g(h)
// and contact friction statistics. Pure functions on arrays: no HDF5, PETSc or MPI. The
// snapshot statistics pack into flat arrays so that a driver can sum them across ranks.
#pragma once
#include "thicken/box.hpp"
#include "thicken/pairs.hpp"
#include "thicken/texture.hpp"
#include <limits>
#include <string>
#include <vector>

namespace thicken {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// ---------------------------------------------------------------------------------------
// Inputs, as read from a run file (docs/file-format.md).

// The /timeseries columns the analysis uses. Row k is the state at the start of step k.
struct TimeSeries {
  std::vector<double> time, strain, dt, shear_rate;
  std::vector<double> stress_xy;    // total σ_xy (solvent + particles)
  std::vector<double> particle_xy;  // Σ_xy = stress_hydro + stress_contact + stress_repulsion
  std::vector<double> sigma_xx, sigma_yy;  // particle normal stresses
  std::vector<double> contacts, z, z_net, overlap_mean, overlap_max;
  std::vector<double> sliding_capped, rolling_capped;
  std::size_t rows() const { return strain.size(); }
};

// One /snapshots/<k>: lab-frame velocities, wrapped positions, realised contact coefficients.
struct Snapshot {
  int index = 0;
  double strain = 0, time = 0, shear_rate = 0, Lx = 1, Ly = 1, le_offset = 0;
  std::vector<Vec2> pos, vel;
  std::vector<double> radius, omega;
  std::vector<double> contact_mu_r, contact_mu_s;
  // The box that reproduces the snapshot's Lees–Edwards offset (strain = le_offset / L_y).
  Box box() const;
};

// ---------------------------------------------------------------------------------------
// Block averages.

// Ratio estimator R = Σ w_k a_k / Σ w_k b_k over samples k, and the same ratio over
// `blocks` contiguous blocks of equal extent in the coordinate c (c non-decreasing); the
// error is the standard error of the block values, std(ddof = 1)/√(blocks used). Empty
// blocks are skipped. `b` empty means b_k = 1 (a weighted mean).
struct BlockEstimate {
  double value = kNaN, error = kNaN;
  std::vector<double> lo, hi, block_value;  // coordinate range and value of each used block
};
BlockEstimate block_ratio(const std::vector<double>& c, const std::vector<double>& w,
                          const std::vector<double>& a, const std::vector<double>& b, int blocks);

// ---------------------------------------------------------------------------------------
// Rheology from the time series.

struct Rheology {
  int intervals = 0;                    // row-to-row intervals in the window
  double strain_start = kNaN, strain_end = kNaN, time_span = kNaN;
  double mean_rate = kNaN;              // ⟨γ̇⟩ = Δγ/Δt over the window
  double mean_rate_err = kNaN;          // block error of Δγ/Δt
  double std_rate = kNaN;               // time-weighted std of the instantaneous γ̇ column
  double stress_xy = kNaN;              // ⟨σ_xy⟩ (total), time-weighted
  double eta_r = kNaN, eta_r_err = kNaN;  // ⟨σ_xy⟩/(η0 ℓ_z ⟨γ̇⟩), block error
  double particle_xy = kNaN, pressure = kNaN;  // ⟨Σ_xy⟩, ⟨P⟩, P = −(Σ_xx + Σ_yy)/2
  double mu = kNaN, mu_err = kNaN;      // ⟨Σ_xy⟩/⟨P⟩, block error
  double contacts = kNaN, z = kNaN, z_net = kNaN, z_net_err = kNaN;
  double overlap_mean = kNaN, overlap_max = kNaN;  // ⟨mean δ_n/h_r⟩, max over the window
  double sliding_capped = kNaN, rolling_capped = kNaN;  // ⟨capped contacts⟩ / ⟨contacts⟩
  BlockEstimate eta_blocks, mu_blocks;
};

// The window is the rows with strain ≥ from_strain; sample k is the interval from row k to
// row k+1 (weight t_{k+1} − t_k), carrying the values of row k. Stresses in σ0, so that
// η_r = ⟨σ̃⟩/⟨γ̇̃⟩.
Rheology steady_rheology(const TimeSeries& ts, double from_strain, int blocks);

// ---------------------------------------------------------------------------------------
// Flow state.

struct FlowState {
  std::string state;   // flowing | jammed | failed | running | packing | empty
  bool jammed = false;
  std::string reason;  // why jammed (the run's message, or the stalled strain)
};
// Jammed when the run file says so, or when the strain advanced by less than
// jam_rate × Δt over the last quarter of the recorded time.
FlowState classify_flow(const std::string& file_state, const std::string& file_message,
                        const TimeSeries& ts, double jam_rate);

// ---------------------------------------------------------------------------------------
// Non-affine velocities.

// Ũ_x = U_x − γ̇ y, Ũ_y = U_y, Ω̃ = Ω − Ω∞ with Ω∞ = −γ̇/2 (ẑ out of the plane), after
// wrapping each position into the box (crossing y = L_y shifts U_x by ∓γ̇ L_y, so a lab
// velocity given at any image gives the same Ũ). Normalised: v' = Ũ/(γ̇ a_s), ω' = Ω̃/γ̇.
struct NonAffine {
  std::vector<double> ux, uy, w;  // Ũ_x, Ũ_y, Ω̃
  std::vector<double> vx, vy, wn; // v'_x, v'_y, ω'
};
NonAffine non_affine(const Box& box, const std::vector<Vec2>& pos, const std::vector<Vec2>& vel,
                     const std::vector<double>& omega, double shear_rate, double a_s);

// ---------------------------------------------------------------------------------------
// Histograms.

// `bins` equal bins on [lo, hi] (x = hi goes into the last bin); values outside are
// counted in below/above; NaNs are counted in `invalid`.
struct Histogram {
  double lo = 0, hi = 1;
  std::vector<double> counts;
  double below = 0, above = 0, invalid = 0;
  Histogram() = default;
  Histogram(double lo, double hi, int bins);
  int bins() const { return static_cast<int>(counts.size()); }
  double width() const { return (hi - lo) / bins(); }
  double edge(int k) const { return lo + (hi - lo) * k / bins(); }
  void add(double x);
  double in_range() const;
  double total() const { return in_range() + below + above; }  // NaNs excluded
  // counts / (total · width): a probability density whose integral over [lo, hi] is the
  // fraction of the values that fell inside.
  std::vector<double> density() const;
  void merge(const Histogram& o);
};

// ---------------------------------------------------------------------------------------
// Gap bins and pair statistics.

// Bin 0: contact, h < h_r (it also holds the rare overlapping pairs h < 0; for the ideal-gas
// normalisation it is [0, h_r)). Then `uniform` bins of width w = range/uniform on a grid
// from 0: bin 1 = [h_r, w), bin k = [(k−1) w, k w) for k ≥ 2, the last ending at the range.
struct GapBins {
  double h_r = 0.005, range = 8;
  int uniform = 80;
  GapBins() = default;
  GapBins(double h_r, double range, int uniform);  // throws std::invalid_argument if w <= h_r
  int size() const { return uniform + 1; }
  double lo(int k) const;
  double hi(int k) const;
  int bin(double h) const;  // −1 when h >= range
};

enum { kSmall = 0, kLarge = 1 };
// Species by radius: large when a > (a_small + a_large)/2 (all small if a_large <= a_small).
std::vector<int> classify_species(const std::vector<double>& radius, double a_small, double a_large);

// Sums over the pairs of one or more snapshots (merge adds them).
struct PairStatistics {
  GapBins bins;
  double particles = 0;                    // Σ N over snapshots
  double sum_vx2 = 0, sum_vy2 = 0, sum_w2 = 0;  // Σ v'_x², v'_y², ω'² over particles
  std::vector<double> pairs;               // pairs per bin (all species)
  std::vector<double> pairs_ss, pairs_sl, pairs_ll;
  std::vector<double> ideal_ss, ideal_sl, ideal_ll;  // ideal-gas expected counts
  std::vector<double> vxvx, vyvy, ww;      // Σ over pairs in the bin of v'_i v'_j
  PairStatistics() = default;
  explicit PairStatistics(const GapBins& b);
  void merge(const PairStatistics& o);
};

// Adds the given pairs (any superset of the pairs with h < range; pairs beyond are skipped)
// of one configuration: gaps by the nearest Lees–Edwards image, products of the normalised
// non-affine velocities, and the ideal-gas counts of each bin for the species numbers.
void accumulate_pairs(PairStatistics& acc, const Box& box, const std::vector<Vec2>& pos,
                      const std::vector<double>& radius, const std::vector<int>& species,
                      const NonAffine& v, const std::vector<PairIndex>& pairs);
// The same over the cell-list pairs find_pairs(box, pos, radius, range).
void accumulate_configuration(PairStatistics& acc, const Box& box, const std::vector<Vec2>& pos,
                              const std::vector<double>& radius, const std::vector<int>& species,
                              const NonAffine& v);
// Ideal-gas expected number of pairs of species (a, b) with gap in [h_lo, h_hi): the
// fraction of the box covered by the annulus between centre distances R + h_lo and
// R + h_hi (R = ā_a + ā_b) times the number of distinct pairs, n_a n_b (a ≠ b) or
// n_a (n_a − 1)/2 (a = b).
double ideal_pair_count(double n_pairs, double R, double h_lo, double h_hi, double area);

// C_vx(h) = ⟨v'_x,i v'_x,j⟩_h / ⟨v'_x²⟩ (likewise C_vy, C_ω), g(h) = pairs / ideal pairs.
// NaN where a bin holds no pair (C) or no ideal pair (g).
struct Correlations {
  std::vector<double> lo, hi, mid, pairs;
  std::vector<double> C_vx, C_vy, C_w;
  std::vector<double> g, g_ss, g_sl, g_ll;
  double mean_vx2 = kNaN, mean_vy2 = kNaN, mean_w2 = kNaN;
};
Correlations correlations(const PairStatistics& s);

// ---------------------------------------------------------------------------------------
// Contact friction: the random-pairing prediction of model.md §5.

// Bin-averaged density of μ^ij = rule(μ^(i), μ^(j)) with both surfaces of the sin4 texture
// (μ = peak·½[sin 4θ + 1], θ uniform) on the bins of `layout`: exact for the min rule
// (P(μ ≤ m) = 1 − [1 − F(m/peak)]²), a midpoint quadrature over both angles otherwise.
std::vector<double> random_pairing_density(FrictionRule rule, double peak, const Histogram& layout);

// ---------------------------------------------------------------------------------------
// The whole analysis.

struct AnalysisOptions {
  double from_strain = 2.0;
  double corr_range = 8.0;   // a_s
  int corr_bins = 0;         // uniform gap bins; 0: range / 0.1
  int omega_bins = 100;
  double omega_max = 5.0;    // P(ω') on [−omega_max, omega_max]
  int mu_bins = 50;
  int blocks = 8;
};

// What the run file tells the analysis about the run (/parameters, root attributes).
struct RunInfo {
  std::string state, state_message;
  double a_small = 1.0, a_large = 1.4, h_r = 0.005;
  double jam_rate = 1e-5, mu_r = 0, mu_s = 1, texture_peak = 1;  // jam_rate: γ̇̃ of a jammed run
  Texture mu_r_texture = Texture::none, mu_s_texture = Texture::none;
  FrictionRule friction_rule = FrictionRule::min;
};

// The fixed layout of every snapshot's statistics (bins, ranges), from the options.
struct AnalysisSetup {
  AnalysisOptions options;
  RunInfo run;
  GapBins gaps;
  Histogram omega_layout, mu_r_layout, mu_s_layout;
};
// Throws std::invalid_argument for inconsistent options (bins, ranges).
AnalysisSetup make_setup(const AnalysisOptions& o, const RunInfo& run);

// The statistics of one or several steady snapshots. `pack` gives a flat array of fixed
// length (setup-dependent) that `unpack` restores, so that ranks can sum them.
struct SnapshotStatistics {
  // Per-snapshot record (only meaningful for a single snapshot).
  double index = -1, strain = kNaN, shear_rate = kNaN, particles = 0, contacts = 0;
  double area = 0, particle_area = 0;  // L_x L_y and Σ π a² (for φ)
  PairStatistics pairs;
  Histogram omega, mu_r, mu_s;
  double sum_mu_r = 0, sum_mu_s = 0, n_mu = 0;
  void merge(const SnapshotStatistics& o);
  std::vector<double> pack() const;
  void unpack(const std::vector<double>& flat, std::size_t offset = 0);
  std::size_t packed_size() const;
};
SnapshotStatistics empty_statistics(const AnalysisSetup& setup);
SnapshotStatistics analyse_snapshot(const Snapshot& s, const AnalysisSetup& setup);
// A snapshot enters the steady-state statistics when strain ≥ from_strain and its γ̇ is
// finite and positive (a failed run's last snapshot has no velocities).
bool steady_snapshot(double strain, double shear_rate, double from_strain);

struct SnapshotRecord {
  int index;
  double strain, shear_rate, particles, contacts, T_g, T_rot;
};

struct FrictionStatistics {
  Texture texture = Texture::none;
  Histogram hist;
  double contacts = 0, mean = kNaN;
  std::vector<double> predicted;       // bin densities (NaN without a texture)
  double predicted_mean = kNaN;        // random pairing (sin4) or the uniform μ
};

struct AnalysisResults {
  AnalysisSetup setup;
  FlowState flow;
  Rheology rheology;
  int snapshots_total = 0;             // in the file
  std::vector<SnapshotRecord> snapshots;  // the steady ones used
  double phi = kNaN;                   // Σ π a² / A of the snapshots used
  Histogram omega_pdf;
  double T_g = kNaN, T_rot = kNaN, T_ratio = kNaN, T_g_err = kNaN, T_rot_err = kNaN;
  Correlations corr;
  double C_w_contact = kNaN, C_vx_contact = kNaN, C_vy_contact = kNaN;
  FrictionStatistics mu_r, mu_s;
};

// `per_snapshot` in snapshot order: merges them (in that order) and derives everything.
AnalysisResults finish_analysis(const AnalysisSetup& setup, const TimeSeries& ts,
                                int snapshots_total,
                                const std::vector<SnapshotStatistics>& per_snapshot);

}  // namespace thicken
