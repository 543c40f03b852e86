// Pair lubrication resistances (model.md §3): leading singular terms of Jeffrey & Onishi (1984)
// and Jeffrey (1992), assembled with the tensor forms of Kim & Karrila ch. 11, reduced to the
// plane. Code units: 6πη0 = 1, so the coefficients "in units of 6πη0" are used as they stand.
//
// 2D conventions (z out of the plane; n = (n_x, n_y) from i to j; W = W ẑ):
//   t     = ẑ × n = (−n_y, n_x)
//   W × n = W (ẑ × n) = W t          n × W = −W t
//   (U × n)_z = U_x n_y − U_y n_x = −t·U
#include "thicken/lubrication.hpp"

#include <algorithm>
#include <cmath>

namespace thicken {

namespace lub {
// model.md §3 (Jeffrey & Onishi 1984; Jeffrey 1992 for the M functions).
double g1_XA(double l) { return 2.0 * l * l / std::pow(1.0 + l, 3); }
double g2_YA(double l) { return (4.0 / 15.0) * l * (2.0 + l + 2.0 * l * l) / std::pow(1.0 + l, 3); }
double g2_YB(double l) { return -(1.0 / 5.0) * l * (4.0 + l) / std::pow(1.0 + l, 2); }
double g2_YC(double l) { return (2.0 / 5.0) * l / (1.0 + l); }
double g4_YC(double l) { return (4.0 / 5.0) * l * l / std::pow(1.0 + l, 4); }
double g1_XG(double l) { return 3.0 * l * l / std::pow(1.0 + l, 3); }
double g2_YG(double l) { return (1.0 / 10.0) * l * (4.0 - l + 7.0 * l * l) / std::pow(1.0 + l, 3); }
double g2_YH(double l) { return (1.0 / 10.0) * l * (2.0 - l) / std::pow(1.0 + l, 2); }
double g5_YH(double l) { return (1.0 / 20.0) * l * l * (1.0 + 7.0 * l) / std::pow(1.0 + l, 2); }
double g1_XM(double l) { return (6.0 / 5.0) * l * l / std::pow(1.0 + l, 3); }
double g4_XM(double l) { return (6.0 / 5.0) * l * l * l / std::pow(1.0 + l, 3); }
double g2_YM(double l) { return (6.0 / 25.0) * l * (1.0 - l + 4.0 * l * l) / std::pow(1.0 + l, 3); }
double g5_YM(double l) {
  return (3.0 / 50.0) * l * l * (7.0 - 10.0 * l + 7.0 * l * l) / std::pow(1.0 + l, 3);
}
}  // namespace lub

namespace {
// The two index patterns of model.md §3, with s the singular factor.
// "B pattern" (YB, XG, YG): 11 = (2/3)a0² g(λ), 12 = (ro²/6)(−4/(1+λ)²) g(λ),
//                           21 = (ro²/6)(4λ²/(1+λ)²) g(1/λ), 22 = −(2/3)a1² g(1/λ).
void b_pattern(double (&c)[2][2], double (*g)(double), double a0, double a1, double s) {
  const double l = a1 / a0, ro = a0 + a1, gl = g(l), gi = g(1.0 / l);
  c[0][0] = s * (2.0 / 3.0) * a0 * a0 * gl;
  c[0][1] = s * (ro * ro / 6.0) * (-4.0 / ((1.0 + l) * (1.0 + l))) * gl;
  c[1][0] = s * (ro * ro / 6.0) * (4.0 * l * l / ((1.0 + l) * (1.0 + l))) * gi;
  c[1][1] = s * (-2.0 / 3.0) * a1 * a1 * gi;
}
// "M pattern" (XM, YM): 11 = (10/9)a0³ g_d(λ), 12 = 21 = (5/36)ro³(8/(1+λ)³) g_o(λ),
//                       22 = (10/9)a1³ g_d(1/λ).
void m_pattern(double (&c)[2][2], double (*gd)(double), double (*go)(double), double a0,
               double a1, double s) {
  const double l = a1 / a0, ro = a0 + a1;
  c[0][0] = s * (10.0 / 9.0) * a0 * a0 * a0 * gd(l);
  c[0][1] = c[1][0] = s * (5.0 / 36.0) * ro * ro * ro * (8.0 / std::pow(1.0 + l, 3)) * go(l);
  c[1][1] = s * (10.0 / 9.0) * a1 * a1 * a1 * gd(1.0 / l);
}

// In-plane components (xx, xy, yy) of the 3D tensors used by the stresslet.
using Vec3 = Eigen::Vector3d;
Vec3 sym2(const Vec2& a, const Vec2& b) {  // a b + b a
  return Vec3(2 * a.x() * b.x(), a.x() * b.y() + a.y() * b.x(), 2 * a.y() * b.y());
}
Vec3 nn_dev(const Vec2& n) {  // nn − I/3 (zz = −1/3 dropped)
  return Vec3(n.x() * n.x() - 1.0 / 3.0, n.x() * n.y(), n.y() * n.y() - 1.0 / 3.0);
}
}  // namespace

namespace {

// The gap-independent coefficients (s_X = s_Y = 1) of a pair of radii.
LubricationFunctions unit_functions(double a_i, double a_j) {
  LubricationFunctions f{};
  const double a0 = a_i, a1 = a_j, l = a1 / a0, ro = a0 + a1;
  const double sX = 1.0, sY = 1.0;

  // XA, YA: 11 = a0 g(λ), 12 = 21 = −a0 g(λ), 22 = a1 g(1/λ).
  f.XA[0][0] = sX * a0 * lub::g1_XA(l);
  f.XA[0][1] = f.XA[1][0] = -f.XA[0][0];
  f.XA[1][1] = sX * a1 * lub::g1_XA(1.0 / l);
  f.YA[0][0] = sY * a0 * lub::g2_YA(l);
  f.YA[0][1] = f.YA[1][0] = -f.YA[0][0];
  f.YA[1][1] = sY * a1 * lub::g2_YA(1.0 / l);

  b_pattern(f.YB, lub::g2_YB, a0, a1, sY);
  b_pattern(f.XG, lub::g1_XG, a0, a1, sX);
  b_pattern(f.YG, lub::g2_YG, a0, a1, sY);

  // YC: 11 = (4/3)a0³ g2(λ), 12 = 21 = (ro³/6) g4(λ), 22 = (4/3)a1³ g2(1/λ).
  f.YC[0][0] = sY * (4.0 / 3.0) * a0 * a0 * a0 * lub::g2_YC(l);
  f.YC[0][1] = f.YC[1][0] = sY * (ro * ro * ro / 6.0) * lub::g4_YC(l);
  f.YC[1][1] = sY * (4.0 / 3.0) * a1 * a1 * a1 * lub::g2_YC(1.0 / l);

  // YH: 11 = (4/3)a0³ g2(λ), 12 = (ro³/6)(8/(1+λ)³) g5(λ),
  //     21 = (ro³/6)(8λ³/(1+λ)³) g5(1/λ), 22 = (4/3)a1³ g2(1/λ).
  const double l3 = std::pow(1.0 + l, 3);
  f.YH[0][0] = sY * (4.0 / 3.0) * a0 * a0 * a0 * lub::g2_YH(l);
  f.YH[0][1] = sY * (ro * ro * ro / 6.0) * (8.0 / l3) * lub::g5_YH(l);
  f.YH[1][0] = sY * (ro * ro * ro / 6.0) * (8.0 * l * l * l / l3) * lub::g5_YH(1.0 / l);
  f.YH[1][1] = sY * (4.0 / 3.0) * a1 * a1 * a1 * lub::g2_YH(1.0 / l);

  m_pattern(f.XM, lub::g1_XM, lub::g4_XM, a0, a1, sX);
  m_pattern(f.YM, lub::g2_YM, lub::g5_YM, a0, a1, sY);
  return f;
}

// A bidisperse system has three radius pairs (in both orders): keep the last few.
const LubricationFunctions& cached_unit_functions(double a_i, double a_j) {
  struct Entry {
    double a_i, a_j;
    LubricationFunctions f;
  };
  constexpr int kSize = 8;
  thread_local Entry cache[kSize];
  thread_local int used = 0, next = 0;
  for (int k = 0; k < used; ++k)
    if (cache[k].a_i == a_i && cache[k].a_j == a_j) return cache[k].f;
  Entry& e = cache[next];
  e = {a_i, a_j, unit_functions(a_i, a_j)};
  next = (next + 1) % kSize;
  used = std::min(used + 1, kSize);
  return e.f;
}

void scale(double (&c)[2][2], double s) {
  for (auto& row : c)
    for (double& v : row) v *= s;
}

}  // namespace

LubricationFunctions lubrication_functions(double a_i, double a_j, double h,
                                           const LubricationParams& p) {
  if (h > p.h_cut) return LubricationFunctions{};  // all zero
  LubricationFunctions f = cached_unit_functions(a_i, a_j);
  const double xi = 2.0 * std::max(h, p.h_min) / (a_i + a_j);
  const double sX = 1.0 / xi;
  const double sY = xi > 1.0 ? 0.0 : std::log(1.0 / xi);  // Y terms dropped where ln(1/ξ) < 0
  for (auto* c : {&f.XA, &f.XG, &f.XM}) scale(*c, sX);
  for (auto* c : {&f.YA, &f.YB, &f.YC, &f.YG, &f.YH, &f.YM}) scale(*c, sY);
  return f;
}

PairStressletCoefficients pair_stresslet_coefficients(const LubricationFunctions& f, const Vec2& n) {
  PairStressletCoefficients c;
  c.n = n;
  for (int b = 0; b < 2; ++b) {
    c.XG[b] = f.XG[0][b] + f.XG[1][b];
    c.YG[b] = f.YG[0][b] + f.YG[1][b];
    c.YH[b] = f.YH[0][b] + f.YH[1][b];
  }
  return c;
}

Vec3 pair_stresslet_strain(const LubricationFunctions& f, const Vec2& n) {
  // (3/2) X^M (nn − I/3)(n·Ê·n) + Y^M (n(Ê·n) + (Ê·n)n − 2nn(n·Ê·n)), X^M and Y^M summed over
  // both rows and columns (the tensors do not depend on α or β).
  const double nEn = n.x() * n.y();
  const Vec2 En(0.5 * n.y(), 0.5 * n.x());
  double XM = 0, YM = 0;
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b) XM += f.XM[a][b], YM += f.YM[a][b];
  return 1.5 * XM * nn_dev(n) * nEn + YM * (sym2(n, En) - nEn * sym2(n, n));
}

PairStresslet pair_stresslet(const LubricationFunctions& f, const Vec2& n) {
  // R_SU column by column: its product with each unit velocity.
  PairStresslet s;
  const PairStressletCoefficients c = pair_stresslet_coefficients(f, n);
  for (int k = 0; k < 6; ++k) {
    double U[6] = {0, 0, 0, 0, 0, 0};
    U[k] = 1;
    s.R_SU.col(k) = stresslet_velocity_product(c, U, U + 3);
  }
  s.R_SE = pair_stresslet_strain(f, n);
  return s;
}

PairResistance lubrication_pair(double a_i, double a_j, const Vec2& n, double h,
                                const LubricationParams& p) {
  if (h > p.h_cut) return PairResistance{};
  return lubrication_pair(lubrication_functions(a_i, a_j, h, p), n, LubricationBlocks::all);
}

PairResistance lubrication_pair(const LubricationFunctions& f, const Vec2& n, LubricationBlocks blocks) {
  PairResistance r;
  r.active = true;
  const bool stresslet = blocks == LubricationBlocks::all;

  const Vec2 t = perp(n);  // ẑ × n
  const Eigen::Matrix2d nn = n * n.transpose();
  const Eigen::Matrix2d tt = Eigen::Matrix2d::Identity() - nn;
  const double nEn = n.x() * n.y();                       // n·Ê·n,  Ê = (x̂ŷ + ŷx̂)/2
  const Vec2 En(0.5 * n.y(), 0.5 * n.x());                // Ê·n
  const double tEn2 = n.x() * n.x() - n.y() * n.y();      // 2 t·Ê·n
  const Vec3 nn_d = nn_dev(n), s_nn = sym2(n, n), s_nt = sym2(n, t), s_nE = sym2(n, En);

  for (int a = 0; a < 2; ++a) {
    const int ra = 3 * a;
    for (int b = 0; b < 2; ++b) {
      const int cb = 3 * b;
      // F_α ← Ũ_β: X^A nn + Y^A (I − nn).
      r.R_FU.block<2, 2>(ra, cb) = f.XA[a][b] * nn + f.YA[a][b] * tt;
      // F_α ← W̃_β: F = −Y^B_βα (n × W) = +Y^B_βα W t, so R = −Y^B_βα t.
      r.R_FU.block<2, 1>(ra, cb + 2) = -f.YB[b][a] * t;
      // T_α ← Ũ_β: T = −Y^B_αβ (Ũ × n)_z = +Y^B_αβ t·Ũ, so R = −Y^B_αβ tᵀ.
      r.R_FU.block<1, 2>(ra + 2, cb) = -f.YB[a][b] * t.transpose();
      // T_α ← W̃_β: (I − nn)·W ẑ = W ẑ.
      r.R_FU(ra + 2, cb + 2) = f.YC[a][b];
      if (stresslet) {
        // S_α ← Ũ_β (S = −R_SU Ũ): X^G (nn − I/3)(n·Ũ) + Y^G (nŨ + Ũn − 2nn(n·Ũ)).
        for (int k = 0; k < 2; ++k)
          r.R_SU.block<3, 1>(ra, cb + k) =
              f.XG[a][b] * nn_d * n(k) + f.YG[a][b] * (sym2(n, Vec2::Unit(k)) - n(k) * s_nn);
        // S_α ← W̃_β: Y^H (n (W×n) + (W×n) n) = Y^H W (nt + tn).
        r.R_SU.block<3, 1>(ra, cb + 2) = f.YH[a][b] * s_nt;
        // S_α ← Ê: (3/2) X^M (nn − I/3)(n·Ê·n) + Y^M (n(Ê·n) + (Ê·n)n − 2nn(n·Ê·n)).
        r.R_SE.segment<3>(ra) += 1.5 * f.XM[a][b] * nn_d * nEn + f.YM[a][b] * (s_nE - nEn * s_nn);
      }
    }
    // Strain on F, T with summed coefficients X^G_α = X^G_1α + X^G_2α (likewise Y^G, Y^H):
    // F_α = X^G_α (n·Ê·n) n + Y^G_α [2Ê·n − 2(n·Ê·n) n] = X^G_α nÊn n + Y^G_α (2 t·Ê·n) t,
    // T_α = −2 Y^H_α ((Ê·n) × n)_z = Y^H_α (2 t·Ê·n).
    const double XGa = f.XG[0][a] + f.XG[1][a];
    const double YGa = f.YG[0][a] + f.YG[1][a];
    const double YHa = f.YH[0][a] + f.YH[1][a];
    r.R_FE.segment<2>(ra) = XGa * nEn * n + YGa * tEn2 * t;
    r.R_FE(ra + 2) = YHa * tEn2;
  }
  return r;
}

}  // namespace thicken
