// Pairwise lubrication (model.md §3): the leading singular terms of the two-sphere resistance
// functions of Jeffrey & Onishi (1984) and Jeffrey (1992), reduced to the plane.
// Owns: the scalar resistance functions and the 6×6 pair blocks. Touches no global state.
#pragma once
#include "thicken/types.hpp"

namespace thicken {

struct LubricationParams {
  double h_cut = 0.3;   // lubrication acts for h <= h_cut (in a_s)
  double h_min = 1e-5;  // gap floor used in ξ
};

// Scalar functions for a pair, each already multiplied by its singular factor s_X = 1/ξ
// (X^A, X^G, X^M) or s_Y = ln(1/ξ) (Y functions; zero where ξ > 1). Index [α][β], 0 = i, 1 = j.
// Dimensional value = 6πη0 × entry (so = entry in code units).
struct LubricationFunctions {
  double XA[2][2], YA[2][2], YB[2][2], YC[2][2];
  double XG[2][2], YG[2][2], YH[2][2], XM[2][2], YM[2][2];
};

// a_i, a_j radii; h the surface gap (floored at h_min internally).
LubricationFunctions lubrication_functions(double a_i, double a_j, double h,
                                           const LubricationParams& p);

// One pair's contribution to the resistance problem, degrees of freedom ordered
// (Ux_i, Uy_i, Ω_i, Ux_j, Uy_j, Ω_j), n the unit normal from i to j, Ũ = V − V∞.
// Hydrodynamic force/torque on the pair:   F = −R_FU·Ũ + R_FE·γ̇
// In-plane stresslet (S_xx, S_xy, S_yy of i, then of j):  S = −R_SU·Ũ + R_SE·γ̇
// for the simple shear E∞ = (γ̇/2)(x̂ŷ + ŷx̂). All zero when h > h_cut.
struct PairResistance {
  Mat6 R_FU = Mat6::Zero();
  Vec6 R_FE = Vec6::Zero();
  Mat6 R_SU = Mat6::Zero();
  Vec6 R_SE = Vec6::Zero();
  bool active = false;
};

PairResistance lubrication_pair(double a_i, double a_j, const Vec2& n, double h,
                                const LubricationParams& p);
// The same from the functions of a pair within h_cut; `force` leaves R_SU and R_SE zero (what
// assembly needs; pair_stresslet below gives the stresslet in the form the sums need).
enum class LubricationBlocks { all, force };
PairResistance lubrication_pair(const LubricationFunctions& f, const Vec2& n, LubricationBlocks blocks);

// The pair's stresslet summed over its two particles, S_i + S_j = −R_SU·(Ũ_i, Ũ_j) + R_SE γ̇:
// the top and bottom rows of lubrication_pair's R_SU and R_SE added, from the functions of
// lubrication_functions.
struct PairStresslet {
  Eigen::Matrix<double, 3, 6> R_SU = Eigen::Matrix<double, 3, 6>::Zero();
  Eigen::Vector3d R_SE = Eigen::Vector3d::Zero();
};
PairStresslet pair_stresslet(const LubricationFunctions& f, const Vec2& n);

// The same velocity part in the compact form the stresslet sums keep per pair (8 numbers, not
// R_SU's 18). With the coefficients summed over the pair's two particles, X^G_β = X^G_iβ +
// X^G_jβ (likewise Y^G, Y^H; β = i, j), and t = ẑ × n,
//   R_SU·(Ũ_i, Ũ_j) = A (nn − I/3) + (n D + D n) − 2B nn + C (nt + tn),
//   A = Σ_β X^G_β n·Ũ_β,  B = Σ_β Y^G_β n·Ũ_β,  C = Σ_β Y^H_β W̃_β,  D = Σ_β Y^G_β Ũ_β,
// the terms X^G (nn − I/3)(n·Ũ) + Y^G (nŨ + Ũn − 2nn(n·Ũ)) + Y^H W̃ (nt + tn) of R_SU summed.
struct PairStressletCoefficients {
  Vec2 n;
  double XG[2], YG[2], YH[2];
};
PairStressletCoefficients pair_stresslet_coefficients(const LubricationFunctions& f, const Vec2& n);
// R_SE of pair_stresslet (the strain part, summed over the two particles).
Eigen::Vector3d pair_stresslet_strain(const LubricationFunctions& f, const Vec2& n);
// R_SU·(Ũ_i, Ũ_j) (in-plane xx, xy, yy) for Ũ_i = U_i[0..2], Ũ_j = U_j[0..2].
inline Eigen::Vector3d stresslet_velocity_product(const PairStressletCoefficients& c, const double* U_i,
                                                  const double* U_j) {
  const double nx = c.n.x(), ny = c.n.y();
  const double ui = nx * U_i[0] + ny * U_i[1], uj = nx * U_j[0] + ny * U_j[1];
  const double A = c.XG[0] * ui + c.XG[1] * uj, B = c.YG[0] * ui + c.YG[1] * uj;
  const double C = c.YH[0] * U_i[2] + c.YH[1] * U_j[2];
  const double Dx = c.YG[0] * U_i[0] + c.YG[1] * U_j[0], Dy = c.YG[0] * U_i[1] + c.YG[1] * U_j[1];
  const double nxy = nx * ny;
  return Eigen::Vector3d(A * (nx * nx - 1.0 / 3.0) + 2 * nx * Dx - 2 * B * nx * nx - 2 * C * nxy,
                         A * nxy + nx * Dy + ny * Dx - 2 * B * nxy + C * (nx * nx - ny * ny),
                         A * (ny * ny - 1.0 / 3.0) + 2 * ny * Dy - 2 * B * ny * ny + 2 * C * nxy);
}

// Hydrodynamic force/torque (F_x, F_y, T of i, then of j) and in-plane stresslets
// (S_xx, S_xy, S_yy of i, then of j) of one pair for the velocities Ũ = V − V∞ and shear rate γ̇.
inline Vec6 lubrication_force_torque(const PairResistance& r, const Vec6& U, double gamma_dot) {
  return -r.R_FU * U + r.R_FE * gamma_dot;
}
inline Vec6 lubrication_stresslet(const PairResistance& r, const Vec6& U, double gamma_dot) {
  return -r.R_SU * U + r.R_SE * gamma_dot;
}

// The λ-functions g(λ) of the leading singular terms (model.md §3; Jeffrey & Onishi 1984,
// Jeffrey 1992), λ = a_j/a_i. Exposed for tests and diagnostics.
namespace lub {
double g1_XA(double lambda);
double g2_YA(double lambda);
double g2_YB(double lambda);
double g2_YC(double lambda);
double g4_YC(double lambda);
double g1_XG(double lambda);
double g2_YG(double lambda);
double g2_YH(double lambda);
double g5_YH(double lambda);
double g1_XM(double lambda);
double g4_XM(double lambda);
double g2_YM(double lambda);
double g5_YM(double lambda);
}  // namespace lub

}  // namespace thicken
