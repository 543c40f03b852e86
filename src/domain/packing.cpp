// Random overlap-free bidisperse packings.
//
// Method
// ------
// 1. Species and box. The number of large discs follows from N and the mixture rule
//    (large_count). Each species gets exactly its radius; the discs are assigned to indices in
//    a random order. The box area is A = Σ π a² / φ and L_x = sqrt(A / aspect),
//    L_y = aspect · L_x, so φ is hit to round-off. The gap margin is not part of φ.
// 2. Start. Centres are drawn uniformly in the final box. All radii are multiplied by a
//    common scale s < 1 chosen so that the scaled packing fraction s² φ is low (kPhiStart).
// 3. Growth. s is raised in stages; in each stage the scaled packing fraction s² φ grows by
//    at most kStagePhiStep, and the last stage has s = 1 exactly. Pairs interact through a
//    soft harmonic energy E = ½ Σ (c_ij − r_ij)² over pairs with r_ij < c_ij, where the
//    contact distance c_ij = s (a_i + a_j) + g and g = min_gap (1 + kGapMargin) + a small
//    absolute floor. Working with a distance slightly larger than required gives the final
//    state some room: a residual overlap below half the margin still leaves every true gap
//    above min_gap.
// 4. Minimisation. Each stage minimises E with FIRE (Bitzek, Koskinen, Gähler, Moseler,
//    Gumbsch, PRL 97, 170201 (2006)): damped molecular dynamics with unit masses and a
//    semi-implicit Euler step, in which the velocity is bent towards the force direction
//    by a mixing factor α, the step grows while the power P = F·v stays positive, and on
//    P <= 0 the particles are moved back half a step, stopped, the step is cut and α reset.
//    A stage is converged when the largest overlap (c_ij − r_ij) is below its tolerance:
//    loose in intermediate stages (their only job is to keep the growth smooth), tight in
//    the last (half the margin). Intermediate stages that hit their iteration cap are just
//    carried on by the next stage. A stage is declared jammed when every net force has
//    dropped below 1e-7 of the largest overlap: FIRE has found a minimum of positive
//    energy, and growing further cannot remove the overlaps.
// 5. Neighbours. Forces use a Verlet list from find_pairs (cell list, strain 0) with range
//    g + skin on the scaled radii. The list is rebuilt at every stage (the radii change) and
//    whenever some particle has moved more than skin/2 since the last build, so that no pair
//    that can touch is ever missing. Positions are wrapped into the box at every rebuild.
// 6. Check. At the end every nearest-image gap with the true radii is tested against
//    min_gap (find_pairs with range min_gap must come back empty); if any fails the last
//    stage is resumed with a tighter tolerance, a few times.
// 7. Numbering. The finished discs are numbered band by band: bands of height 2 a_max across
//    y, each by x. Neighbours then lie within a few hundred indices of each other, so that the
//    loops over pairs touch memory nearly in order (at N = 4·10⁴ the assembly took a third less
//    time than with the random numbering; docs/performance.md). Simple shear moves discs along
//    x, within their band, so the numbering stays local through a run.
// 8. Restarts. Near φ_J the jamming fraction of a finite system fluctuates from one random
//    start to the next (widely for small N), so a jammed attempt is abandoned and the whole
//    procedure restarts from fresh random positions, up to kAttempts times, before a
//    std::runtime_error reports the failure. Growing more slowly was tried and does not
//    help: the failures come from the random start, not from the compression rate.
//
// Determinism: all random numbers come from one std::mt19937_64 turned into doubles and
// indices by hand (not by the standard distributions, whose algorithms are left to the
// library), and forces are accumulated in the sorted pair order, so a request always gives
// the same packing on a given build.
#include "thicken/packing.hpp"
#include "thicken/pairs.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>

namespace thicken {

namespace {

constexpr double kGapMargin = 0.1;      // relative extra gap used in the soft energy
constexpr double kGapFloor = 1e-4;      // absolute extra gap, in units of a_small
constexpr double kPhiStart = 0.5;       // scaled packing fraction of the random start
constexpr double kStagePhiStep = 0.02;  // growth of s² φ per stage
constexpr double kSkin = 0.3;           // Verlet skin, in units of a_small
constexpr double kStageTol = 2e-3;      // overlap tolerance of intermediate stages (× a_small)
constexpr long kStageMaxIter = 4000;     // FIRE iterations per intermediate stage
constexpr long kFinalMaxIter = 200000;   // ... for the last stage
constexpr int kCheckRetries = 4;        // tighter re-minimisations if the strict check fails
constexpr int kAttempts = 8;            // random starts before giving up
// Jammed: every net force below this fraction of the largest overlap (harmonic stiffness 1).
constexpr double kJamForceRatio = 1e-7;

// FIRE parameters (the values suggested by Bitzek et al.); times in units where the
// stiffness and the masses are 1.
constexpr int kFireDelay = 5;
constexpr double kFireIncrease = 1.1;
constexpr double kFireDecrease = 0.5;
constexpr double kFireAlpha0 = 0.1;
constexpr double kFireAlphaShrink = 0.99;
constexpr double kFireDt0 = 0.05;
constexpr double kFireDtMax = 0.4;
constexpr double kFireDtMin = 1e-4;

// Renumbers the discs band by band (method, step 7): band ⌊y / height⌋, then x.
void number_in_bands(Packing& p, double height) {
  const int N = static_cast<int>(p.pos.size());
  std::vector<int> order(N);
  for (int i = 0; i < N; ++i) order[i] = i;
  auto band = [&](int i) { return std::floor(p.pos[i].y() / height); };
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    return band(a) != band(b) ? band(a) < band(b) : p.pos[a].x() != p.pos[b].x() ? p.pos[a].x() < p.pos[b].x() : a < b;
  });
  const std::vector<Vec2> pos = p.pos;
  const std::vector<double> radius = p.radius;
  for (int k = 0; k < N; ++k) {
    p.pos[k] = pos[order[k]];
    p.radius[k] = radius[order[k]];
  }
}

[[noreturn]] void fail(const std::string& what) {
  throw std::runtime_error("make_packing: " + what);
}

std::string num(double x) {
  std::ostringstream s;
  s.precision(6);
  s << x;
  return s.str();
}

// Uniform in [0, 1) from the top 53 bits.
double uniform01(std::mt19937_64& rng) {
  return static_cast<double>(rng() >> 11) * (1.0 / 9007199254740992.0);
}

// Soft discs in the unsheared box, minimised with FIRE.
class SoftDiscs {
 public:
  SoftDiscs(const Box& box, std::vector<Vec2>& x, const std::vector<double>& radius, double gap,
            double skin)
      : box_(box), x_(x), a_(radius), scaled_(radius), gap_(gap), skin_(skin),
        v_(x.size(), Vec2::Zero()), f_(x.size(), Vec2::Zero()) {
    rebuild();
  }

  void set_scale(double s) {
    for (std::size_t i = 0; i < a_.size(); ++i) scaled_[i] = s * a_[i];
    rebuild();
    std::fill(v_.begin(), v_.end(), Vec2::Zero());
  }

  enum class Outcome { converged, jammed, out_of_iterations };

  // FIRE until the largest overlap is below tol. Stops early as `jammed` when the forces have
  // all but vanished while overlaps remain (a minimum of positive energy). The largest
  // overlap left is in max_overlap(); iterations() counts all iterations so far.
  Outcome relax(double tol, long max_iter) {
    double dt = kFireDt0, alpha = kFireAlpha0;
    int positive = 0;
    const std::size_t n = x_.size();
    for (long it = 0;; ++it) {
      if (needs_rebuild()) rebuild();
      max_overlap_ = compute_forces();
      if (max_overlap_ < tol) return Outcome::converged;
      if (it == max_iter) return Outcome::out_of_iterations;
      ++iterations_;

      double P = 0, ff = 0, fmax2 = 0;
      for (std::size_t i = 0; i < n; ++i) {
        P += f_[i].dot(v_[i]);
        const double f2 = f_[i].squaredNorm();
        ff += f2;
        fmax2 = std::max(fmax2, f2);
      }
      if (fmax2 < kJamForceRatio * kJamForceRatio * max_overlap_ * max_overlap_)
        return Outcome::jammed;
      if (P > 0) {
        if (++positive > kFireDelay) {
          dt = std::min(dt * kFireIncrease, kFireDtMax);
          alpha *= kFireAlphaShrink;
        }
      } else {
        positive = 0;
        dt = std::max(dt * kFireDecrease, kFireDtMin);
        alpha = kFireAlpha0;
        for (std::size_t i = 0; i < n; ++i) {
          x_[i] -= 0.5 * dt * v_[i];
          v_[i].setZero();
        }
      }
      // Semi-implicit Euler with the FIRE velocity mixing.
      for (std::size_t i = 0; i < n; ++i) v_[i] += dt * f_[i];
      if (P > 0 && ff > 0) {
        double vv = 0;
        for (std::size_t i = 0; i < n; ++i) vv += v_[i].squaredNorm();
        const double mix = alpha * std::sqrt(vv / ff);
        for (std::size_t i = 0; i < n; ++i) v_[i] = (1 - alpha) * v_[i] + mix * f_[i];
      }
      for (std::size_t i = 0; i < n; ++i) x_[i] += dt * v_[i];
    }
  }

  double max_overlap() const { return max_overlap_; }
  long iterations() const { return iterations_; }
  void wrap_all() {
    for (auto& r : x_) box_.wrap(r);
  }

 private:
  // Minimum image in the unsheared box.
  Vec2 separation(const Vec2& ri, const Vec2& rj) const {
    double dx = rj.x() - ri.x(), dy = rj.y() - ri.y();
    dx -= box_.Lx * std::nearbyint(dx * inv_lx_);
    dy -= box_.Ly * std::nearbyint(dy * inv_ly_);
    return Vec2(dx, dy);
  }

  bool needs_rebuild() const {
    const double limit2 = 0.25 * skin_ * skin_;
    for (std::size_t i = 0; i < x_.size(); ++i)
      if ((x_[i] - x_built_[i]).squaredNorm() > limit2) return true;
    return false;
  }

  void rebuild() {
    wrap_all();
    pairs_ = find_pairs(box_, x_, scaled_, gap_ + skin_);
    x_built_ = x_;
  }

  // Harmonic forces; returns the largest overlap c_ij − r_ij (0 if none).
  double compute_forces() {
    std::fill(f_.begin(), f_.end(), Vec2::Zero());
    double worst = 0;
    for (const auto& p : pairs_) {
      const int i = p.first, j = p.second;
      const Vec2 d = separation(x_[i], x_[j]);
      const double c = scaled_[i] + scaled_[j] + gap_;
      const double r2 = d.squaredNorm();
      if (r2 >= c * c) continue;
      const double r = std::sqrt(r2);
      const double overlap = c - r;
      worst = std::max(worst, overlap);
      // Coincident centres (measure zero): push apart along x.
      const Vec2 n = r > 0 ? Vec2(d / r) : Vec2(1, 0);
      f_[i] -= overlap * n;
      f_[j] += overlap * n;
    }
    return worst;
  }

  const Box& box_;
  std::vector<Vec2>& x_;
  const std::vector<double>& a_;
  std::vector<double> scaled_;
  double gap_, skin_;
  double inv_lx_ = 1 / box_.Lx, inv_ly_ = 1 / box_.Ly;
  std::vector<Vec2> v_, f_, x_built_;
  std::vector<PairIndex> pairs_;
  double max_overlap_ = std::numeric_limits<double>::infinity();
  long iterations_ = 0;
};

void validate(const PackingRequest& req) {
  if (req.N < 2) fail("N = " + std::to_string(req.N) + ": need at least 2 particles");
  if (!(req.a_small > 0) || !(req.a_large > 0))
    fail("radii must be positive (a_small = " + num(req.a_small) +
         ", a_large = " + num(req.a_large) + ")");
  if (req.a_large < req.a_small)
    fail("a_large = " + num(req.a_large) + " is smaller than a_small = " + num(req.a_small));
  if (!(req.large_fraction >= 0 && req.large_fraction <= 1))
    fail("large_fraction = " + num(req.large_fraction) + " is outside [0, 1]");
  if (!(req.aspect > 0) || !std::isfinite(req.aspect))
    fail("aspect = L_y/L_x = " + num(req.aspect) + " must be positive");
  if (!(req.min_gap >= 0) || !std::isfinite(req.min_gap))
    fail("min_gap = " + num(req.min_gap) + " must be >= 0");
  if (!(req.interaction_range >= 0))
    fail("interaction_range = " + num(req.interaction_range) + " must be >= 0");
  if (!(req.phi > 0))
    fail("phi = " + num(req.phi) + " must be positive");
  if (!(req.phi < kPackingPhiMax))
    fail("phi = " + num(req.phi) + " is at or above " + num(kPackingPhiMax) +
         ", the random close packing (jamming) fraction of this bidisperse mixture; "
         "no overlap-free random packing exists");
}

}  // namespace

int large_count(int N, double a_small, double a_large, double f, Mixture mixture) {
  if (N <= 0) return 0;
  if (mixture == Mixture::number) {
    const long n = std::lround(N * f);
    return static_cast<int>(std::clamp<long>(n, 0, N));
  }
  const double s2 = a_small * a_small, l2 = a_large * a_large;
  int best = 0;
  double best_err = std::numeric_limits<double>::infinity();
  for (int n = 0; n <= N; ++n) {
    const double large = n * l2, total = large + (N - n) * s2;
    const double err = std::abs(large / total - f);
    if (err < best_err) {
      best_err = err;
      best = n;
    }
  }
  return best;
}

PackingRequest packing_request(const Params& p) {
  PackingRequest req;
  req.N = p.N;
  req.phi = p.phi;
  req.a_small = p.a_small;
  req.a_large = p.a_large;
  req.large_fraction = p.large_fraction;
  req.mixture = p.mixture == "area" ? Mixture::area : Mixture::number;
  req.aspect = p.aspect;
  req.min_gap = p.h_r;
  req.seed = p.seed;
  req.interaction_range = p.h_cut;
  return req;
}

Particles packed_particles(const Packing& pk) {
  Particles p;
  const int n = static_cast<int>(pk.pos.size());
  p.resize(n);
  for (int i = 0; i < n; ++i) {
    p.id[i] = i;
    p.pos[i] = pk.pos[i];
    p.radius[i] = pk.radius[i];
  }
  return p;
}

double area_fraction(const Box& box, const std::vector<double>& radius) {
  double sum = 0;
  for (double a : radius) sum += kPi * a * a;
  return sum / (box.Lx * box.Ly);
}

double min_surface_gap(const Box& box, const std::vector<Vec2>& pos,
                       const std::vector<double>& radius) {
  if (pos.size() != radius.size())
    throw std::invalid_argument("min_surface_gap: pos and radius differ in length");
  if (pos.size() < 2) return std::numeric_limits<double>::infinity();
  const double a_min = *std::min_element(radius.begin(), radius.end());
  // Widen the search until some pair is found; pairs not returned have larger gaps than
  // every pair that is. Once the range exceeds L_x + L_y every pair is returned.
  for (double range = std::max(0.5 * a_min, 1e-3);; range *= 2) {
    const auto pairs = find_pairs(box, pos, radius, range);
    if (pairs.empty()) continue;
    double gap = std::numeric_limits<double>::infinity();
    for (const auto& p : pairs) {
      const Vec2 d = box.separation(pos[p.first], pos[p.second]).d;
      gap = std::min(gap, d.norm() - radius[p.first] - radius[p.second]);
    }
    return gap;
  }
}

std::string oversized_box(const Box& box, double a_max, int N) {
  // The pair search lays a grid of cells of side 2 a_max over the box (pairs.hpp).
  const double cells = (box.Lx / (2 * a_max)) * (box.Ly / (2 * a_max)), max_cells = 1e7 + 1e3 * N;
  if (cells <= max_cells) return "";
  return "the pair search would need " + num(cells) + " cells of side 2 a_max, at most " + num(max_cells);
}

namespace {

// N radii, n_large of them a_large, in random order (Fisher–Yates; the modulo bias of a
// 64-bit draw is negligible).
std::vector<double> random_species(const PackingRequest& req, int n_large, std::mt19937_64& rng) {
  std::vector<double> radius(req.N, req.a_small);
  std::fill(radius.begin(), radius.begin() + n_large, req.a_large);
  for (int i = req.N - 1; i > 0; --i) {
    const int j = static_cast<int>(rng() % static_cast<std::uint64_t>(i + 1));
    std::swap(radius[i], radius[j]);
  }
  return radius;
}

// The box of the requested aspect in which the discs fill φ exactly; refused when nearest
// images would not be unique, when the pair search would need too many cells, or when discs
// thickened by min_gap/2 would reach jamming.
Box packing_box(const PackingRequest& req, const std::vector<double>& radius, double a_max) {
  double disc_area = 0, thick_area = 0;
  for (double a : radius) {
    disc_area += kPi * a * a;
    const double b = a + 0.5 * req.min_gap;
    thick_area += kPi * b * b;
  }
  const double A = disc_area / req.phi;
  Box box;
  box.Lx = std::sqrt(A / req.aspect);
  box.Ly = req.aspect * box.Lx;
  box.strain = 0;
  const std::string N = std::to_string(req.N);
  const double L_need = 2 * (2 * a_max + req.interaction_range);
  if (!(box.Lx > L_need && box.Ly > L_need))
    fail("box " + num(box.Lx) + " x " + num(box.Ly) + " (N = " + N + ", phi = " + num(req.phi) +
         ", aspect = " + num(req.aspect) + ") is too small: both sides must exceed 2 (2 a_max + " +
         num(req.interaction_range) + ") = " + num(L_need) +
         " for nearest images to be unique; use more particles or an aspect closer to 1");
  if (const std::string big = oversized_box(box, a_max, req.N); !big.empty())
    fail("phi = " + num(req.phi) + " with N = " + N + " would need a box of " + num(box.Lx) + " x " + num(box.Ly) +
         " a_s: " + big + "; give a larger -phi or more particles");
  const double phi_thick = thick_area / A;
  if (!(phi_thick < kPackingPhiMax))
    fail("phi = " + num(req.phi) + " with min_gap = " + num(req.min_gap) +
         ": discs of radius a + min_gap/2 would fill " + num(phi_thick) + ", at or above jamming (" +
         num(kPackingPhiMax) + "); lower phi or min_gap");
  return box;
}

}  // namespace

Packing make_packing(const PackingRequest& req) {
  validate(req);
  const int N = req.N;
  const int n_large = large_count(N, req.a_small, req.a_large, req.large_fraction, req.mixture);
  std::mt19937_64 rng(req.seed);
  Packing out;
  out.radius = random_species(req, n_large, rng);
  const double a_max = n_large > 0 ? req.a_large : req.a_small;
  out.box = packing_box(req, out.radius, a_max);

  // Working gap of the soft energy: a margin above min_gap.
  const double gap = req.min_gap * (1 + kGapMargin) + kGapFloor * req.a_small;

  SoftDiscs::Outcome last = SoftDiscs::Outcome::converged;
  double last_overlap = 0;
  long iterations = 0;
  const double final_tol = 0.5 * (gap - req.min_gap);
  const double phi_start = std::min(kPhiStart, req.phi);
  const int stages =
      1 + static_cast<int>(std::ceil((req.phi - phi_start) / kStagePhiStep - 1e-9));
  out.pos.resize(N);
  for (int attempt = 0; attempt < kAttempts; ++attempt) {
    // A fresh random start; the generator stream simply continues, so retries stay
    // deterministic.
    for (auto& r : out.pos) {
      const double x = uniform01(rng), y = uniform01(rng);
      r = Vec2(x * out.box.Lx, y * out.box.Ly);
    }
    SoftDiscs discs(out.box, out.pos, out.radius, gap, kSkin * req.a_small);

    // Growth stages in the scaled packing fraction s² φ.
    last = SoftDiscs::Outcome::converged;
    for (int k = 1; k < stages && last != SoftDiscs::Outcome::jammed; ++k) {
      const double phi_k = phi_start + (req.phi - phi_start) * k / stages;
      discs.set_scale(std::sqrt(phi_k / req.phi));
      last = discs.relax(kStageTol * req.a_small, kStageMaxIter);
    }
    if (last != SoftDiscs::Outcome::jammed) {
      discs.set_scale(1.0);
      double tol = final_tol;
      for (int check = 0; check <= kCheckRetries; ++check) {
        last = discs.relax(tol, kFinalMaxIter);
        if (last != SoftDiscs::Outcome::converged) break;
        discs.wrap_all();
        // The strict test with the true radii.
        if (find_pairs(out.box, out.pos, out.radius, req.min_gap).empty()) {
          number_in_bands(out, 2 * a_max);
          return out;
        }
        tol *= 0.25;
      }
    }
    last_overlap = discs.max_overlap();
    iterations += discs.iterations();
  }
  fail("could not reach phi = " + num(req.phi) + " with every gap >= min_gap = " +
       num(req.min_gap) + " (N = " + std::to_string(N) + ", seed = " +
       std::to_string(req.seed) + ") in " + std::to_string(kAttempts) + " random starts (" +
       std::to_string(iterations) + " FIRE iterations); the last " +
       (last == SoftDiscs::Outcome::jammed ? "jammed" : "ran out of iterations") +
       " with a largest residual overlap of " + num(last_overlap) +
       ". Lower phi or min_gap, use more particles, or try another seed");
}

}  // namespace thicken
