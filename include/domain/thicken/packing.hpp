// Initial configurations: overlap-free random bidisperse packings in the periodic box
// (model.md §1). Pure geometry (Eigen + std), no MPI/PETSc/HDF5.
#pragma once
#include "thicken/box.hpp"
#include "thicken/params.hpp"
#include "thicken/particles.hpp"
#include <string>
#include <vector>

namespace thicken {

// What `large_fraction` is a fraction of: the number of particles, or their total area.
enum class Mixture { number, area };

// Packing fractions at or above this are refused: random close packing (frictionless jamming)
// of the default 50:50, size-ratio-1.4 mixture is φ_J ≈ 0.84.
constexpr double kPackingPhiMax = 0.84;

struct PackingRequest {
  int N = 400;
  double phi = 0.76;  // target φ = Σ π a² / (L_x L_y), geometric radii (min_gap NOT added)
  double a_small = 1.0, a_large = 1.4;
  double large_fraction = 0.5;  // fraction of the number, or of the area (see `mixture`)
  Mixture mixture = Mixture::number;
  double aspect = 1.0;    // L_y / L_x
  double min_gap = 0.005; // every pair ends with surface gap >= min_gap (h_r)
  unsigned seed = 1;      // seeds std::mt19937_64; same request → bit-identical packing
  // Largest surface gap at which pairs interact (lubrication cut-off h_cut = 0.3 a_s). The box
  // must exceed 2 (2 a_max + interaction_range) in both directions so that every interacting
  // pair has a unique nearest image.
  double interaction_range = 0.3;
};

struct Packing {
  Box box;  // strain 0
  std::vector<Vec2> pos;        // wrapped into [0, L_x) × [0, L_y)
  std::vector<double> radius;   // exactly a_small or a_large; the species at random places
};

// Number of large particles for N particles: number mixture round(N f); area mixture the
// count whose large-area fraction n a_l² / (n a_l² + (N − n) a_s²) is closest to f (ties go
// to the smaller count).
int large_count(int N, double a_small, double a_large, double large_fraction, Mixture mixture);

// What is wrong with a box far too large for its N particles of largest radius a_max (a typo
// in an exponent of -phi or of a text configuration's box line), or "".
std::string oversized_box(const Box& box, double a_max, int N);

// Random overlap-free packing with φ equal to req.phi to round-off and every nearest-image
// surface gap >= req.min_gap. Throws std::runtime_error with a clear message for an
// impossible request or if the packing jams before reaching the target. The discs come
// numbered band by band (bands of height 2 a_max across y, each by x), so that neighbours
// have nearby indices.
Packing make_packing(const PackingRequest& req);

// The particles of a packing at rest: ids 0 … N−1 in packing order, positions, radii.
Particles packed_particles(const Packing& pk);

// The packing a run's parameters ask for (-N, -phi, -seed, the mixture and box shape, gaps of
// at least h_r, interactions up to h_cut).
PackingRequest packing_request(const Params& p);

// Σ π a² / (L_x L_y).
double area_fraction(const Box& box, const std::vector<double>& radius);

// Smallest surface gap r − a_i − a_j over all pairs i < j, nearest (Lees–Edwards) image;
// negative for an overlap, +∞ for fewer than two particles.
double min_surface_gap(const Box& box, const std::vector<Vec2>& pos,
                       const std::vector<double>& radius);

}  // namespace thicken
