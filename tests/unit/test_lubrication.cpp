// Tests of the pair lubrication resistances (model.md §3). Code units: 6πη0 = 1.
// DOFs per pair (Ux_i, Uy_i, Ω_i, Ux_j, Uy_j, Ω_j); stresslets (Sxx, Sxy, Syy of i, then j).
#include "thicken/drag.hpp"
#include "thicken/lubrication.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

using namespace thicken;

namespace {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Mat7 = Eigen::Matrix<double, 7, 7>;

const LubricationParams kP{};

Vec2 unit(double angle) { return Vec2(std::cos(angle), std::sin(angle)); }

Mat6 drag_diag(double a_i, double a_j) {
  Vec6 d;
  d << drag_translation(a_i), drag_translation(a_i), drag_rotation(a_i), drag_translation(a_j),
      drag_translation(a_j), drag_rotation(a_j);
  return d.asDiagonal();
}

// Exchanges the labels i ↔ j in a 6-vector / 6×6 matrix (both for DOFs and stresslets).
Mat6 swap_perm() {
  Mat6 P = Mat6::Zero();
  P.block<3, 3>(0, 3).setIdentity();
  P.block<3, 3>(3, 0).setIdentity();
  return P;
}

struct Response {
  Vec6 FT, S;
};

// Oracle: the explicit 3D vector forms of model.md §3 transcribed literally with Eigen 3-vector
// algebra (cross products, dyads), using the scalar functions of the code. It checks the 2D
// reduction (signs of ẑ × n, W × n, (U × n)_z) and the transposed index orders Y^B_βα, X^G_α.
Response spec_forms(double a_i, double a_j, const Vec2& n2, double h, const Vec6& U, double gd) {
  const LubricationFunctions f = lubrication_functions(a_i, a_j, h, kP);
  const Vec3 n(n2.x(), n2.y(), 0.0);
  const Mat3 I = Mat3::Identity(), nn = n * n.transpose();
  Mat3 E = Mat3::Zero();
  E(0, 1) = E(1, 0) = 0.5 * gd;
  const Vec3 En = E * n;
  const double nEn = n.dot(En);
  Vec3 Ub[2], Wb[2];
  for (int b = 0; b < 2; ++b) {
    Ub[b] = Vec3(U(3 * b), U(3 * b + 1), 0.0);
    Wb[b] = Vec3(0.0, 0.0, U(3 * b + 2));
  }
  Response r;
  for (int a = 0; a < 2; ++a) {
    Vec3 F = Vec3::Zero(), T = Vec3::Zero();
    Mat3 S = Mat3::Zero();
    for (int b = 0; b < 2; ++b) {
      const Vec3& u = Ub[b];
      const Vec3& w = Wb[b];
      F -= f.XA[a][b] * n.dot(u) * n + f.YA[a][b] * (I - nn) * u + f.YB[b][a] * n.cross(w);
      T -= f.YB[a][b] * u.cross(n) + f.YC[a][b] * (I - nn) * w;
      const Vec3 wn = w.cross(n);
      S -= f.XG[a][b] * (nn - I / 3.0) * n.dot(u) +
           f.YG[a][b] * (n * u.transpose() + u * n.transpose() - 2.0 * nn * n.dot(u)) +
           f.YH[a][b] * (n * wn.transpose() + wn * n.transpose());
      S += 1.5 * f.XM[a][b] * (nn - I / 3.0) * nEn +
           f.YM[a][b] * (n * En.transpose() + En * n.transpose() - 2.0 * nn * nEn);
    }
    const double XG = f.XG[0][a] + f.XG[1][a], YG = f.YG[0][a] + f.YG[1][a],
                 YH = f.YH[0][a] + f.YH[1][a];
    F += XG * nEn * n + YG * (2.0 * En - 2.0 * nEn * n);
    T -= 2.0 * YH * En.cross(n);
    r.FT.segment<3>(3 * a) << F.x(), F.y(), T.z();
    r.S.segment<3>(3 * a) << S(0, 0), S(0, 1), S(1, 1);
    EXPECT_NEAR(S.trace(), 0.0, 1e-10 * (1.0 + S.norm()));
  }
  return r;
}

double rel_err(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).norm() / std::max(1e-300, std::max(a.norm(), b.norm()));
}

// Random pairs: radii 1 and 1.4 in both orders and equal, gaps over [h_min, h_cut], any normal.
struct PairCase {
  double a_i, a_j, h;
  Vec2 n;
};
std::vector<PairCase> random_pairs(int count, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  const double radii[3][2] = {{1.0, 1.4}, {1.4, 1.0}, {1.0, 1.0}};
  std::vector<PairCase> out;
  for (int k = 0; k < count; ++k) {
    const auto& r = radii[k % 3];
    const double h = std::exp(std::log(kP.h_min) + u(rng) * std::log(kP.h_cut / kP.h_min));
    out.push_back({r[0], r[1], h, unit(2 * kPi * u(rng))});
  }
  return out;
}

Vec6 random_vec6(std::mt19937& rng) {
  std::normal_distribution<double> g(0, 1);
  Vec6 v;
  for (int k = 0; k < 6; ++k) v(k) = g(rng);
  return v;
}

}  // namespace

// ---------------------------------------------------------------- scalar functions

TEST(LubricationG, HandValuesAtLambdaOne) {
  EXPECT_NEAR(lub::g1_XA(1), 1.0 / 4, 1e-15);
  EXPECT_NEAR(lub::g2_YA(1), 1.0 / 6, 1e-15);
  EXPECT_NEAR(lub::g2_YB(1), -1.0 / 4, 1e-15);
  EXPECT_NEAR(lub::g2_YC(1), 1.0 / 5, 1e-15);
  EXPECT_NEAR(lub::g4_YC(1), 1.0 / 20, 1e-15);
  EXPECT_NEAR(lub::g1_XG(1), 3.0 / 8, 1e-15);
  EXPECT_NEAR(lub::g2_YG(1), 1.0 / 8, 1e-15);
  EXPECT_NEAR(lub::g2_YH(1), 1.0 / 40, 1e-15);
  EXPECT_NEAR(lub::g5_YH(1), 1.0 / 10, 1e-15);
  EXPECT_NEAR(lub::g1_XM(1), 3.0 / 20, 1e-15);
  EXPECT_NEAR(lub::g4_XM(1), 3.0 / 20, 1e-15);
  EXPECT_NEAR(lub::g2_YM(1), 3.0 / 25, 1e-15);
  EXPECT_NEAR(lub::g5_YM(1), 3.0 / 100, 1e-15);
}

TEST(LubricationG, HandValuesAtLambdaOnePointFour) {
  // λ = 7/5, 1 + λ = 12/5; exact rationals worked out by hand.
  const double l = 1.4;
  EXPECT_NEAR(lub::g1_XA(l), 245.0 / 864, 1e-15);
  EXPECT_NEAR(lub::g2_YA(l), 427.0 / 2160, 1e-15);
  EXPECT_NEAR(lub::g2_YB(l), -21.0 / 80, 1e-15);
  EXPECT_NEAR(lub::g2_YC(l), 7.0 / 30, 1e-15);
  EXPECT_NEAR(lub::g4_YC(l), 245.0 / 5184, 1e-15);
  EXPECT_NEAR(lub::g1_XG(l), 245.0 / 576, 1e-15);
  EXPECT_NEAR(lub::g2_YG(l), 119.0 / 720, 1e-15);
  EXPECT_NEAR(lub::g2_YH(l), 7.0 / 480, 1e-15);
  EXPECT_NEAR(lub::g5_YH(l), 147.0 / 800, 1e-15);
  EXPECT_NEAR(lub::g1_XM(l), 49.0 / 288, 1e-15);
  EXPECT_NEAR(lub::g4_XM(l), 343.0 / 1440, 1e-15);
  EXPECT_NEAR(lub::g2_YM(l), 217.0 / 1200, 1e-15);
  EXPECT_NEAR(lub::g5_YM(l), 343.0 / 6000, 1e-15);
  // And at 1/λ = 5/7 (used by the 22 and 21 entries): g1_XA(5/7) = 2(25/49)/(12/7)³ = 175/864.
  EXPECT_NEAR(lub::g1_XA(1 / l), 175.0 / 864, 1e-15);
  EXPECT_NEAR(lub::g2_YB(1 / l), -(1.0 / 5) * (5.0 / 7) * (33.0 / 7) / (144.0 / 49), 1e-15);
}

TEST(LubricationFunctions, EqualSpheresClosedForms) {
  for (double h : {1e-4, 1e-3, 1e-2, 0.1, 0.3}) {
    const double xi = h;  // ξ = 2h/(a_i + a_j) = h for a = 1
    const double L = std::log(1 / xi);
    const auto f = lubrication_functions(1, 1, h, kP);
    EXPECT_NEAR(f.YA[0][0], L / 6, 1e-13);
    EXPECT_NEAR(f.YA[1][1], L / 6, 1e-13);
    EXPECT_NEAR(f.YA[0][1], -L / 6, 1e-13);
    EXPECT_NEAR(f.XA[0][0], 1 / (4 * xi), 1e-13 / xi);
    EXPECT_NEAR(f.YB[0][0], -L / 6, 1e-13);      // (2/3)(−1/4)
    EXPECT_NEAR(f.YB[1][0], -L / 6, 1e-13);      // (4/6)(4/4)(−1/4)
    EXPECT_NEAR(f.YB[1][1], L / 6, 1e-13);
    EXPECT_NEAR(f.YC[0][0], 4 * L / 15, 1e-13);  // (4/3)(1/5)
    EXPECT_NEAR(f.YC[0][1], L / 15, 1e-13);      // (8/6)(1/20)
    EXPECT_NEAR(f.XG[0][0], 1 / (4 * xi), 1e-13 / xi);  // (2/3)(3/8)
    EXPECT_NEAR(f.YH[0][0], L / 30, 1e-13);      // (4/3)(1/40)
    EXPECT_NEAR(f.YH[0][1], 2 * L / 15, 1e-13);  // (8/6)(8/8)(1/10)
    EXPECT_NEAR(f.XM[0][0], 1 / (6 * xi), 1e-13 / xi);  // (10/9)(3/20)
    EXPECT_NEAR(f.XM[0][1], 1 / (6 * xi), 1e-13 / xi);  // (5/36)(8)(8/8)(3/20)
    EXPECT_NEAR(f.YM[0][0], 2 * L / 15, 1e-13);  // (10/9)(3/25)
    EXPECT_NEAR(f.YM[0][1], L / 30, 1e-13);      // (5/36)(8)(3/100)
  }
}

TEST(LubricationFunctions, UnequalSpheresDependOnLambdaAndInverse) {
  // a_i = 1, a_j = 1.4, h = 0.01: ξ = 0.02/2.4.
  const double h = 0.01, xi = 2 * h / 2.4, L = std::log(1 / xi);
  const auto f = lubrication_functions(1.0, 1.4, h, kP);
  EXPECT_NEAR(f.XA[0][0], (245.0 / 864) / xi, 1e-12);
  EXPECT_NEAR(f.XA[1][1], 1.4 * (175.0 / 864) / xi, 1e-12);  // a1 g1(1/λ) = a0 g1(λ)
  EXPECT_NEAR(f.YB[0][0], (2.0 / 3) * (-21.0 / 80) * L, 1e-13);
  EXPECT_NEAR(f.YB[0][1], -(2.0 / 3) * (-21.0 / 80) * L, 1e-13);
  // YB22 = −(2/3)a1² g2_YB(1/λ), g2_YB(5/7) = −(1/5)(5/7)(33/7)/(12/7)² = −11/48.
  EXPECT_NEAR(f.YB[1][1], -(2.0 / 3) * 1.96 * (-11.0 / 48) * L, 1e-13);
  EXPECT_NEAR(f.YB[1][0], -f.YB[1][1], 1e-13);
  EXPECT_NEAR(f.YC[1][1], (4.0 / 3) * 2.744 * (2.0 / 5) * (5.0 / 12) * L, 1e-12);
  EXPECT_NEAR(f.YC[0][1], (2.4 * 2.4 * 2.4 / 6) * (245.0 / 5184) * L, 1e-13);
  EXPECT_EQ(f.YC[1][0], f.YC[0][1]);
}

TEST(LubricationFunctions, YTermsVanishWhereXiExceedsOne) {
  LubricationParams p;
  p.h_cut = 10;
  const auto f = lubrication_functions(1, 1, 1.5, p);  // ξ = 1.5
  EXPECT_NEAR(f.XA[0][0], 0.25 / 1.5, 1e-14);
  EXPECT_NEAR(f.XM[0][1], 1 / (6 * 1.5), 1e-14);
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b) {
      EXPECT_EQ(f.YA[a][b], 0.0);
      EXPECT_EQ(f.YB[a][b], 0.0);
      EXPECT_EQ(f.YC[a][b], 0.0);
      EXPECT_EQ(f.YG[a][b], 0.0);
      EXPECT_EQ(f.YH[a][b], 0.0);
      EXPECT_EQ(f.YM[a][b], 0.0);
    }
}

// ---------------------------------------------------------------- pair blocks

TEST(LubricationPair, MatchesSpecVectorForms) {
  std::mt19937 rng(11);
  for (const auto& c : random_pairs(60, 1)) {
    const PairResistance r = lubrication_pair(c.a_i, c.a_j, c.n, c.h, kP);
    ASSERT_TRUE(r.active);
    for (int k = 0; k < 3; ++k) {
      const Vec6 U = random_vec6(rng);
      const double gd = k == 0 ? 0.0 : (k == 1 ? 1.0 : -0.7);
      const Response o = spec_forms(c.a_i, c.a_j, c.n, c.h, U, gd);
      EXPECT_LT(rel_err(lubrication_force_torque(r, U, gd), o.FT), 1e-13);
      EXPECT_LT(rel_err(lubrication_stresslet(r, U, gd), o.S), 1e-13);
    }
    // Strain alone (Ũ = 0), so that R_FE and R_SE are checked on their own.
    const Response o = spec_forms(c.a_i, c.a_j, c.n, c.h, Vec6::Zero(), 1.0);
    EXPECT_LT(rel_err(r.R_FE, o.FT), 1e-13);
    EXPECT_LT(rel_err(r.R_SE, o.S), 1e-13);
  }
}

TEST(LubricationPair, SignsForSimpleConfigurations) {
  // n = x̂, equal spheres, h = 0.01. Rotating i alone (W̃_i = +1): T_i = −Y^C_11 < 0 and the
  // force on i is −(R_FU)(0..1, 2) = Y^B_11 W t with Y^B_11 < 0 and t = ŷ, i.e. along −ŷ
  // (i rolls on j like a wheel: spinning counter-clockwise pushes it down along j's surface).
  const PairResistance r = lubrication_pair(1, 1, Vec2(1, 0), 0.01, kP);
  const double L = std::log(100.0);
  Vec6 W = Vec6::Zero();
  W(2) = 1;
  const Vec6 F = lubrication_force_torque(r, W, 0);
  EXPECT_NEAR(F(2), -4 * L / 15, 1e-12);
  EXPECT_NEAR(F(0), 0, 1e-14);
  EXPECT_NEAR(F(1), -L / 6, 1e-12);
  EXPECT_NEAR(F(4), L / 6, 1e-12);
  EXPECT_NEAR(F(5), -L / 15, 1e-12);
  // Strain along n = x̂: n·Ê·n = 0, 2 t·Ê·n = 1. The tangential strain force pushes i along +t
  // = +ŷ and j along −ŷ, i.e. the doublet is turned clockwise like the vorticity Ω∞ = −γ̇/2.
  EXPECT_NEAR(r.R_FE(0), 0, 1e-14);
  EXPECT_GT(r.R_FE(1), 0);
  EXPECT_NEAR(r.R_FE(4), -r.R_FE(1), 1e-13);
  // Along the extensional axis n = (1,1)/√2 the strain force on i points at j (+n): the gap
  // resists the affine separation.
  const Vec2 n = unit(kPi / 4);
  const PairResistance e = lubrication_pair(1, 1.4, n, 0.01, kP);
  EXPECT_GT(e.R_FE.segment<2>(0).dot(n), 0);
  EXPECT_NEAR(e.R_FE.segment<2>(0).dot(perp(n)), 0, 1e-12);
}

TEST(LubricationPair, ResistanceSymmetricPositiveSemiDefinite) {
  for (const auto& c : random_pairs(90, 2)) {
    const PairResistance r = lubrication_pair(c.a_i, c.a_j, c.n, c.h, kP);
    const double scale = r.R_FU.norm();
    EXPECT_LT((r.R_FU - r.R_FU.transpose()).norm(), 1e-14 * scale);
    Eigen::SelfAdjointEigenSolver<Mat6> es(r.R_FU);
    const Vec6 ev = es.eigenvalues();
    // Null space: two uniform translations and the rigid rotation of the doublet; the rest
    // (squeeze, two shear/rolling modes) strictly positive.
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(ev(k), 0.0, 1e-12 * scale);
    const double sY = std::log((c.a_i + c.a_j) / (2 * std::max(c.h, kP.h_min)));
    EXPECT_GT(ev(3), 0.01 * sY);
    // With the one-body drag on the diagonal: positive definite, λ_min ≥ min drag = 1.
    Eigen::SelfAdjointEigenSolver<Mat6> ed(r.R_FU + drag_diag(c.a_i, c.a_j));
    EXPECT_GT(ed.eigenvalues()(0), 1.0 - 1e-9);
  }
}

TEST(LubricationPair, UniformTranslationGivesNothing) {
  for (const auto& c : random_pairs(30, 3)) {
    const PairResistance r = lubrication_pair(c.a_i, c.a_j, c.n, c.h, kP);
    Vec6 U;
    U << 0.3, -1.1, 0.0, 0.3, -1.1, 0.0;
    EXPECT_LT(lubrication_force_torque(r, U, 0).norm(), 1e-12 * r.R_FU.norm());
    EXPECT_LT(lubrication_stresslet(r, U, 0).norm(), 1e-12 * r.R_SU.norm());
  }
}

TEST(LubricationPair, SqueezeForceIsReducedRadiusSquaredOverGap) {
  const double v = 0.37;
  for (const auto& radii : {std::pair<double, double>{1, 1}, {1, 1.4}, {1.4, 1}}) {
    const double a_i = radii.first, a_j = radii.second;
    const double at = a_i * a_j / (a_i + a_j);
    const Vec2 n = unit(0.9);
    for (double h : {0.2, 1e-2, 1e-3, 1e-4, 2e-5}) {
      const PairResistance r = lubrication_pair(a_i, a_j, n, h, kP);
      Vec6 U = Vec6::Zero();
      U.segment<2>(0) = 0.6 * v * n + Vec2(0.2, 0.1);  // i moves toward j ...
      U.segment<2>(3) = -0.4 * v * n + Vec2(0.2, 0.1); // ... relative speed v, plus a drift
      const Vec6 F = lubrication_force_torque(r, U, 0);
      const double expect = at * at * v / h;  // 6πη0 ã² v / h
      // Repulsive: pushes i back along −n and j along +n, no tangential part, no torque.
      EXPECT_NEAR(-F.segment<2>(0).dot(n) / expect, 1.0, 1e-12) << "h=" << h;
      EXPECT_NEAR(F.segment<2>(3).dot(n) / expect, 1.0, 1e-12);
      EXPECT_NEAR(F.segment<2>(0).dot(perp(n)), 0, 1e-12 * expect);
      EXPECT_NEAR(F(2), 0, 1e-12 * expect);
      EXPECT_NEAR(F(5), 0, 1e-12 * expect);
    }
    // Below the floor the force is that at h_min.
    const PairResistance r = lubrication_pair(a_i, a_j, n, 1e-7, kP);
    const double xa = n.dot(r.R_FU.block<2, 2>(0, 0) * n);
    EXPECT_NEAR(xa / (at * at / kP.h_min), 1.0, 1e-12);
  }
}

TEST(LubricationPair, ForcesSumToZero) {
  std::mt19937 rng(5);
  for (const auto& c : random_pairs(60, 4)) {
    const PairResistance r = lubrication_pair(c.a_i, c.a_j, c.n, c.h, kP);
    const Vec6 U = random_vec6(rng);
    const Vec6 F = lubrication_force_torque(r, U, 0);
    const double s = r.R_FU.norm() * U.norm();
    EXPECT_LT((F.segment<2>(0) + F.segment<2>(3)).norm(), 1e-13 * s);
    EXPECT_LT((r.R_FE.segment<2>(0) + r.R_FE.segment<2>(3)).norm(), 1e-13 * r.R_FE.norm());
  }
}

// Angular momentum. The spec's coefficients satisfy T_i + T_j + ro n × F_j = 0 EXACTLY with the
// contact lever ro = a_i + a_j (not the centre distance r = ro + h) for the translation, rotation
// and strain terms alike: e.g. Y^B_12 + Y^B_22 = ro Y^A_22, Y^C_11 + Y^C_12 = ro Y^B_12,
// Y^H_1 + Y^H_2 = −ro Y^G_2. With r the residual is h n × F_j, i.e. O(ξ) relative.
// Equivalently, the rigid rotation of the doublet about i with lever ro is a null vector of R_FU.
TEST(LubricationPair, TorquesBalanceWithContactLever) {
  std::mt19937 rng(6);
  for (const auto& c : random_pairs(60, 5)) {
    const PairResistance r = lubrication_pair(c.a_i, c.a_j, c.n, c.h, kP);
    const double ro = c.a_i + c.a_j;
    const auto balance = [&](const Vec6& F, double lever) {
      return F(2) + F(5) + lever * cross(c.n, F.segment<2>(3));
    };
    const Vec6 U = random_vec6(rng);
    const Vec6 F = lubrication_force_torque(r, U, 0);
    const double s = r.R_FU.norm() * U.norm();
    EXPECT_LT(std::abs(balance(F, ro)), 1e-13 * s);
    EXPECT_LT(std::abs(balance(r.R_FE, ro)), 1e-13 * r.R_FE.norm());
    // The balance about the centre distance r = ro + h is off by h (n × F_j)_z.
    EXPECT_NEAR(balance(F, ro + c.h), c.h * cross(c.n, F.segment<2>(3)), 1e-13 * s);
    Vec6 rigid;
    rigid << 0, 0, 1, ro * perp(c.n).x(), ro * perp(c.n).y(), 1;
    EXPECT_LT((r.R_FU * rigid).norm(), 1e-13 * r.R_FU.norm() * ro);
  }
  // A case where the lever matters: tangential sliding of j, equal spheres, h = 0.2.
  const Vec2 n(1, 0);
  const PairResistance r = lubrication_pair(1, 1, n, 0.2, kP);
  Vec6 U = Vec6::Zero();
  U(4) = 1;
  const Vec6 F = lubrication_force_torque(r, U, 0);
  EXPECT_NEAR(F(2) + F(5) + 2.0 * cross(n, F.segment<2>(3)), 0.0, 1e-14);
  EXPECT_GT(std::abs(F(2) + F(5) + 2.2 * cross(n, F.segment<2>(3))), 0.02);
}

TEST(LubricationPair, LabelSwapGivesPermutedBlocks) {
  const Mat6 P = swap_perm();
  for (const auto& c : random_pairs(45, 7)) {
    const PairResistance r = lubrication_pair(c.a_i, c.a_j, c.n, c.h, kP);
    const PairResistance s = lubrication_pair(c.a_j, c.a_i, -c.n, c.h, kP);
    EXPECT_LT(rel_err(s.R_FU, P * r.R_FU * P), 1e-13);
    EXPECT_LT(rel_err(s.R_FE, P * r.R_FE), 1e-13);
    EXPECT_LT(rel_err(s.R_SU, P * r.R_SU * P), 1e-13);
    EXPECT_LT(rel_err(s.R_SE, P * r.R_SE), 1e-13);
  }
}

// The two reduced forms used by the assembly and the stresslet sums give the full pair's blocks:
// R_FU and R_FE alone, and the stresslet rows summed over the two particles.
TEST(LubricationPair, AssemblyAndStressletFormsMatchTheFullBlocks) {
  for (const auto& c : random_pairs(40, 11)) {
    const PairResistance r = lubrication_pair(c.a_i, c.a_j, c.n, c.h, kP);
    const LubricationFunctions f = lubrication_functions(c.a_i, c.a_j, c.h, kP);
    const PairResistance force = lubrication_pair(f, c.n, LubricationBlocks::force);
    EXPECT_EQ((force.R_FU - r.R_FU).norm(), 0.0);
    EXPECT_EQ((force.R_FE - r.R_FE).norm(), 0.0);
    EXPECT_EQ(force.R_SU.norm() + force.R_SE.norm(), 0.0);
    const PairStresslet s = pair_stresslet(f, c.n);
    const Eigen::Matrix<double, 3, 6> rows = r.R_SU.topRows<3>() + r.R_SU.bottomRows<3>();
    EXPECT_LT((s.R_SU - rows).norm(), 1e-13 * rows.norm());
    EXPECT_LT((s.R_SE - (r.R_SE.head<3>() + r.R_SE.tail<3>())).norm(), 1e-13 * r.R_SE.norm());
    EXPECT_GT(rows.norm(), 1e-2);  // within h_cut: the comparison is not of zeros
  }
}

// Lorentz reciprocity: the force per unit γ̇ equals the (negative) sensitivity of the total
// xy-stresslet to Ũ, R_FE = (R_SU.row(1) + R_SU.row(4))ᵀ, which makes the power identity of §7
// exact. The dissipation D_H = Ũ·R_FU·Ũ − 2γ̇ Ũ·R_FE + γ̇² ΣS_xy is a quadratic form in (Ũ, γ̇):
// the 7×7 grand resistance [R_FU, −R_FE; −R_FEᵀ, R_SE_xy,i + R_SE_xy,j] is PSD. With the
// leading terms it is even singular beyond the 3 rigid modes: the pair moving as a rigid doublet
// in the strain dissipates nothing at this order (X part: 3/2 ΣX^M = ro² X^A_11 exactly).
TEST(LubricationPair, ReciprocityAndGrandResistance) {
  for (const auto& c : random_pairs(90, 8)) {
    const PairResistance r = lubrication_pair(c.a_i, c.a_j, c.n, c.h, kP);
    const Vec6 recip = (r.R_SU.row(1) + r.R_SU.row(4)).transpose();
    EXPECT_LT(rel_err(r.R_FE, recip), 1e-13);
    Mat7 G;
    G.block<6, 6>(0, 0) = r.R_FU;
    G.block<6, 1>(0, 6) = -r.R_FE;
    G.block<1, 6>(6, 0) = -r.R_FE.transpose();
    G(6, 6) = r.R_SE(1) + r.R_SE(4);
    Eigen::SelfAdjointEigenSolver<Mat7> es(G);
    // Exactly four null modes (translations, rigid rotation, rigid doublet in the strain); the
    // other three positive. A wrong factor in X^M/Y^M (or G vs A) makes the 4th mode non-null.
    for (int k = 0; k < 4; ++k) EXPECT_NEAR(es.eigenvalues()(k), 0.0, 1e-12 * G.norm());
    EXPECT_GT(es.eigenvalues()(4), 1e-6 * G.norm());
    EXPECT_GT(G(6, 6), 0);
    // Free pair (drag added, F = 0, γ̇ = 1): D_H (drag included in R_FU, isolated-sphere
    // stresslets left out on both sides) equals the pair's lubrication stresslet Σ S_xy.
    const Mat6 M = r.R_FU + drag_diag(c.a_i, c.a_j);
    const Vec6 U = M.ldlt().solve(r.R_FE);
    const double DH = U.dot(M * U) - 2 * U.dot(r.R_FE) + G(6, 6);
    const Vec6 S = lubrication_stresslet(r, U, 1.0);
    EXPECT_NEAR(DH, S(1) + S(4), 1e-10 * G.norm());
    EXPECT_GT(DH, 0);
  }
}

TEST(LubricationPair, CutoffAndGapFloor) {
  const Vec2 n = unit(0.4);
  const PairResistance out = lubrication_pair(1, 1.4, n, kP.h_cut + 1e-12, kP);
  EXPECT_FALSE(out.active);
  EXPECT_EQ(out.R_FU.norm() + out.R_FE.norm() + out.R_SU.norm() + out.R_SE.norm(), 0.0);
  const auto fo = lubrication_functions(1, 1.4, kP.h_cut + 1e-12, kP);
  EXPECT_EQ(fo.XA[0][0], 0.0);
  EXPECT_EQ(fo.YM[1][1], 0.0);
  const PairResistance in = lubrication_pair(1, 1.4, n, kP.h_cut - 1e-12, kP);
  EXPECT_TRUE(in.active);
  // Just inside: X^A_11 = ã²/h_cut with ã = 1.4/2.4.
  const double at = 1.4 / 2.4;
  EXPECT_NEAR(n.dot(in.R_FU.block<2, 2>(0, 0) * n), at * at / kP.h_cut, 1e-9);
  EXPECT_GT(in.R_SE.norm(), 0);
  EXPECT_TRUE(lubrication_pair(1, 1.4, n, kP.h_cut, kP).active);  // h ≤ h_cut acts
  // Gap floor: any h ≤ h_min (including contact and overlap) gives the h_min block.
  const PairResistance floor = lubrication_pair(1, 1.4, n, kP.h_min, kP);
  for (double h : {0.5 * kP.h_min, 0.0, -1e-3}) {
    const PairResistance r = lubrication_pair(1, 1.4, n, h, kP);
    EXPECT_EQ((r.R_FU - floor.R_FU).norm(), 0.0);
    EXPECT_EQ((r.R_FE - floor.R_FE).norm(), 0.0);
    EXPECT_EQ((r.R_SU - floor.R_SU).norm(), 0.0);
    EXPECT_EQ((r.R_SE - floor.R_SE).norm(), 0.0);
  }
  EXPECT_NE((lubrication_pair(1, 1.4, n, 2 * kP.h_min, kP).R_FU - floor.R_FU).norm(), 0.0);
}

// ---------------------------------------------------------------- reversible collision

namespace {
// Two equal free spheres (a = 1) in simple shear γ̇ = 1, lubrication + drag only, free space.
// State (x_i, y_i, x_j, y_j). Each model (inside / outside the lubrication cutoff) is integrated
// as a smooth field: RK4 steps, and a step that crosses h = h_cut is shortened by bisection to
// end on it, so that the force jump at the cutoff costs no accuracy.
using State = Eigen::Vector4d;
constexpr double kGd = 1.0;

double gap(const State& s) { return (s.segment<2>(2) - s.segment<2>(0)).norm() - 2.0; }

State velocity(const State& s, bool inside) {
  const Vec2 d = s.segment<2>(2) - s.segment<2>(0);
  Vec6 U = Vec6::Zero();
  if (inside) {
    LubricationParams p;
    p.h_cut = 1e300;  // smooth continuation of the inside model; the caller handles the cutoff
    const PairResistance r = lubrication_pair(1, 1, d.normalized(), d.norm() - 2.0, p);
    const Mat6 M = r.R_FU + drag_diag(1, 1);
    U = M.ldlt().solve(r.R_FE * kGd);  // 0 = −(drag + R_FU)Ũ + R_FE γ̇
  }
  return State(U(0) + kGd * s(1), U(1), U(3) + kGd * s(3), U(4));  // Ũ + u∞(R), u∞ = γ̇ y x̂
}

State rk4(const State& s, double dt, bool inside) {
  const State k1 = velocity(s, inside), k2 = velocity(s + 0.5 * dt * k1, inside),
              k3 = velocity(s + 0.5 * dt * k2, inside), k4 = velocity(s + dt * k3, inside);
  return s + (dt / 6) * (k1 + 2 * k2 + 2 * k3 + k4);
}

struct Sample {
  double dx, dy, h;
};

std::vector<Sample> collide(double dx0, double dy0, double dt) {
  State s(0, 0, dx0, dy0);
  const double hc = LubricationParams{}.h_cut;
  bool inside = gap(s) <= hc;
  std::vector<Sample> out;
  out.push_back({dx0, dy0, gap(s)});
  for (int step = 0; step < 1000000 && s(2) - s(0) < -dx0; ++step) {
    State next = rk4(s, dt, inside);
    if ((gap(next) <= hc) != inside) {
      double lo = 0, hi = dt;  // gap(rk4(s, lo)) on the current side, hi beyond
      for (int it = 0; it < 200 && hi - lo > 1e-16; ++it) {
        const double mid = 0.5 * (lo + hi);
        ((gap(rk4(s, mid, inside)) <= hc) == inside ? lo : hi) = mid;
      }
      next = rk4(s, hi, inside);
      inside = !inside;
    }
    s = next;
    out.push_back({s(2) - s(0), s(3) - s(1), gap(s)});
  }
  return out;
}

double dy_at(const std::vector<Sample>& tr, double x) {
  for (size_t k = 1; k < tr.size(); ++k)
    if (tr[k - 1].dx <= x && x <= tr[k].dx) {
      const double w = (x - tr[k - 1].dx) / (tr[k].dx - tr[k - 1].dx);
      return (1 - w) * tr[k - 1].dy + w * tr[k].dy;
    }
  ADD_FAILURE() << "dx = " << x << " not on the trajectory";
  return 0;
}
}  // namespace

TEST(LubricationCollision, ReversibleInShear) {
  // j starts upstream above i (Δx = −3, Δy = 1.2): the shear brings it over i.
  const double dx0 = -3.0, dy0 = 1.2;
  const std::vector<Sample> tr = collide(dx0, dy0, 1e-3);
  ASSERT_GT(tr.back().dx, 3.0 - 1e-9);
  for (size_t k = 1; k < tr.size(); ++k) ASSERT_GT(tr[k].dx, tr[k - 1].dx);  // monotone in Δx
  size_t kmin = 0;
  for (size_t k = 0; k < tr.size(); ++k)
    if (tr[k].h < tr[kmin].h) kmin = k;
  // Closest approach: positive gap, above the floor, reached at Δx ≈ 0 (symmetry).
  EXPECT_GT(tr[kmin].h, kP.h_min);
  EXPECT_LT(tr[kmin].h, 0.05);  // a real collision, deep in the lubrication range
  EXPECT_NEAR(tr[kmin].dx, 0.0, 2e-3);
  EXPECT_GT(dy_at(tr, 0.0), 2.0);  // the spheres pass over each other without overlap
  // Symmetric about closest approach: Δy(−Δx) = Δy(Δx). Tolerance: linear interpolation
  // between RK4 samples (Δx step ≲ 2e-3, curvature ≲ 1 → ~1e-6); the RK4 error is far smaller.
  for (double x : {0.1, 0.5, 1.0, 1.5, 2.0, 2.3, 2.5, 2.9})
    EXPECT_NEAR(dy_at(tr, -x), dy_at(tr, x), 2e-6) << "dx = " << x;
  // The pair leaves with its initial offset, to the RK4 error: the cutoff-aware stepping keeps it
  // O(dt⁴) (observed ~1e-14 at dt = 1e-3, ~7e-11 at dt = 1e-2); the tolerances leave margin.
  EXPECT_NEAR(tr.back().dy, dy0, 1e-10);
  // Regression pin (this implementation, dt = 1e-3): minimum gap of this collision.
  EXPECT_NEAR(tr[kmin].h, 1.6317e-2, 1e-6);
  EXPECT_NEAR(collide(dx0, dy0, 1e-2).back().dy, dy0, 1e-8);
}
