// Hertz contacts, friction springs and Coulomb caps (model.md §4).
#include "thicken/contact.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace thicken;

namespace {
Vec2 unit(double angle) { return Vec2(std::cos(angle), std::sin(angle)); }
double reduced(double a, double b) { return a * b / (a + b); }

// Independent rigid-body kinematics in 3D: velocity of the surface point R + r of a body
// moving with U and spinning with Ω ẑ.
Eigen::Vector3d surface_velocity(const Vec2& U, double omega, const Vec2& r) {
  return Eigen::Vector3d(U.x(), U.y(), 0) +
         Eigen::Vector3d(0, 0, omega).cross(Eigen::Vector3d(r.x(), r.y(), 0));
}
double cross3z(const Vec2& a, const Vec2& b) {
  return Eigen::Vector3d(a.x(), a.y(), 0).cross(Eigen::Vector3d(b.x(), b.y(), 0)).z();
}
}  // namespace

// ---------------------------------------------------------------- normal force

TEST(Hertz, ValueForGivenOverlap) {
  ContactParams p;  // kn = 1e5
  const Vec2 n(0.6, 0.8);
  const Vec2 F = hertz_force(1e-3, n, p);
  const double expected = 1e5 * std::pow(1e-3, 1.5);  // 3.16227766...
  EXPECT_NEAR(F.norm(), expected, 1e-12 * expected);
  EXPECT_NEAR(F.norm(), 3.1622776601683795, 1e-12);
  // δ^{3/2}: quadrupling δ multiplies the force by 8.
  EXPECT_NEAR(hertz_force(4e-3, n, p).norm() / F.norm(), 8.0, 1e-12);
  // Linear in k_n.
  p.kn = 2e5;
  EXPECT_NEAR(hertz_force(1e-3, n, p).norm(), 2 * expected, 1e-12 * expected);
}

TEST(Hertz, PushesIAwayFromJ) {
  ContactParams p;
  const Vec2 n = unit(0.7);  // from i to j
  const Vec2 F = hertz_force(2e-3, n, p);
  EXPECT_LT(F.dot(n), 0.0);
  EXPECT_NEAR(F.dot(n), -F.norm(), 1e-12 * F.norm());  // exactly along −n
  EXPECT_NEAR(cross(F, n), 0.0, 1e-12 * F.norm());
}

TEST(Hertz, ActiveOnlyBelowRoughnessLength) {
  ContactParams p;  // h_r = 0.005
  EXPECT_TRUE(in_contact(0.0049, p));
  EXPECT_TRUE(in_contact(-0.01, p));
  EXPECT_FALSE(in_contact(0.005, p));
  EXPECT_FALSE(in_contact(0.006, p));
}

TEST(Hertz, OverlapWithGapFloor) {
  ContactParams p;  // h_r = 0.005, h_min = 1e-5
  EXPECT_NEAR(normal_overlap(0.002, p), 0.003, 1e-15);
  EXPECT_NEAR(normal_overlap(0.0049, p), 0.0001, 1e-15);
  // h below the floor is evaluated at h_min.
  EXPECT_NEAR(normal_overlap(1e-5, p), 0.00499, 1e-15);
  EXPECT_NEAR(normal_overlap(0.0, p), 0.00499, 1e-15);
  EXPECT_NEAR(normal_overlap(-0.01, p), 0.00499, 1e-15);
  // And the force saturates accordingly.
  const Vec2 n(1, 0);
  ContactSprings s;
  const auto c1 = contact_force(-0.01, n, 1, 1, 1, 0, s, p);
  const auto c2 = contact_force(1e-6, n, 1, 1, 1, 0, s, p);
  const double f = p.kn * std::pow(0.00499, 1.5);
  EXPECT_NEAR(c1.Fn.x(), -f, 1e-12 * f);
  EXPECT_NEAR(c2.Fn.x(), -f, 1e-12 * f);
  EXPECT_NEAR(c1.delta, 0.00499, 1e-15);
}

TEST(Hertz, TangentialStiffness) {
  EXPECT_NEAR(tangential_stiffness(7.0, 2.0), 1.0, 1e-15);
  EXPECT_NEAR(tangential_stiffness(3.5, 1e-3), 1000.0, 1e-10);
  // In contact_force: k_t = (2/7) k_n δ^{1/2}, seen through an uncapped spring.
  ContactParams p;
  const Vec2 n(1, 0);
  ContactSprings s;
  s.xi_t = Vec2(0, 1e-6);
  const auto c = contact_force(0.002, n, 1, 1, 1, 0, s, p);
  const double kt = (2.0 / 7.0) * p.kn * std::sqrt(0.003);
  EXPECT_FALSE(c.sliding_capped);
  EXPECT_NEAR(c.Ft.y(), -kt * 1e-6, 1e-12 * kt * 1e-6);
  EXPECT_NEAR(c.Ft.x(), 0.0, 1e-18);
}

// ---------------------------------------------------------------- spring rates

TEST(SlidingRate, PureTranslationIsTangentialPart) {
  const Vec2 n(1, 0);
  const Vec2 r = sliding_spring_rate(Vec2(0.3, 0.7), 1, 0, 1.4, 0, n);
  EXPECT_NEAR(r.x(), 0.0, 1e-15);
  EXPECT_NEAR(r.y(), 0.7, 1e-15);
  // Oblique normal: rate = dU − (dU·n) n, orthogonal to n.
  const Vec2 m = unit(0.9), dU(-0.4, 1.1);
  const Vec2 r2 = sliding_spring_rate(dU, 1, 0, 1.4, 0, m);
  EXPECT_NEAR(r2.dot(m), 0.0, 1e-15);
  EXPECT_NEAR((r2 - (dU - dU.dot(m) * m)).norm(), 0.0, 1e-15);
  // Sign: U_i − U_j, not U_j − U_i.
  EXPECT_NEAR(r2.dot(perp(m)), dU.dot(perp(m)), 1e-15);
}

TEST(SlidingRate, NormalRelativeMotionGivesNoRate) {
  const Vec2 n = unit(-2.1);
  EXPECT_NEAR(sliding_spring_rate(2.5 * n, 1, 0, 1.4, 0, n).norm(), 0.0, 1e-15);
  EXPECT_NEAR(sliding_spring_rate(-0.3 * n, 1.4, 0, 1, 0, n).norm(), 0.0, 1e-15);
}

TEST(SlidingRate, RotationOfEachParticleWithItsOwnRadius) {
  const Vec2 n(1, 0);  // t = (0, 1)
  const double a_i = 1.0, a_j = 1.4;
  // Only i spins: its surface at the contact moves by a_i Ω_i t.
  Vec2 r = sliding_spring_rate(Vec2::Zero(), a_i, 0.5, a_j, 0.0, n);
  EXPECT_NEAR(r.x(), 0.0, 1e-15);
  EXPECT_NEAR(r.y(), 0.5, 1e-15);
  // Only j spins: j's surface moves by −a_j Ω_j t, so the slip of i relative to j is +a_j Ω_j t.
  r = sliding_spring_rate(Vec2::Zero(), a_i, 0.0, a_j, 0.5, n);
  EXPECT_NEAR(r.x(), 0.0, 1e-15);
  EXPECT_NEAR(r.y(), 0.7, 1e-15);
  // Negative spin flips the sign.
  r = sliding_spring_rate(Vec2::Zero(), a_i, -0.5, a_j, 0.0, n);
  EXPECT_NEAR(r.y(), -0.5, 1e-15);
  // Rotated normal: along t = perp(n).
  const Vec2 m = unit(2.3);
  r = sliding_spring_rate(Vec2::Zero(), a_i, 0.0, a_j, 2.0, m);
  EXPECT_NEAR((r - 2.8 * perp(m)).norm(), 0.0, 1e-14);
}

TEST(SlidingRate, MatchesRigidBodyKinematics) {
  // Slip = velocity of i's surface point minus j's at the contact, tangential part.
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int k = 0; k < 200; ++k) {
    const Vec2 n = unit(3.2 * u(rng));
    const double a_i = 1.0 + 0.4 * (u(rng) > 0), a_j = 1.0 + 0.4 * (u(rng) > 0);
    const Vec2 Ui(u(rng), u(rng)), Uj(u(rng), u(rng));
    const double wi = u(rng), wj = u(rng);
    const Eigen::Vector3d vi = surface_velocity(Ui, wi, a_i * n);
    const Eigen::Vector3d vj = surface_velocity(Uj, wj, -a_j * n);
    Vec2 slip(vi.x() - vj.x(), vi.y() - vj.y());
    slip -= slip.dot(n) * n;
    const Vec2 r = sliding_spring_rate(Ui - Uj, a_i, wi, a_j, wj, n);
    EXPECT_NEAR((r - slip).norm(), 0.0, 1e-14);
  }
}

TEST(SlidingRate, RollingWithoutSlipHasNoSlidingRate) {
  const Vec2 n = unit(0.4);
  // Equal spheres rolling on each other: Ω_i = −Ω_j.
  EXPECT_NEAR(sliding_spring_rate(Vec2::Zero(), 1.0, 0.8, 1.0, -0.8, n).norm(), 0.0, 1e-15);
  // Unequal spheres: a_i Ω_i = −a_j Ω_j.
  EXPECT_NEAR(sliding_spring_rate(Vec2::Zero(), 1.0, 1.4, 1.4, -1.0, n).norm(), 0.0, 1e-15);
  // ... while the rolling spring does grow.
  EXPECT_GT(rolling_spring_rate(1.0, 0.8, 1.0, -0.8, n).norm(), 0.1);
}

TEST(RollingRate, ValueSignAndReducedRadius) {
  const Vec2 n(1, 0);
  const double a_i = 1.0, a_j = 1.4, ar = reduced(a_i, a_j);  // 0.58333...
  EXPECT_NEAR(ar, 1.4 / 2.4, 1e-15);
  Vec2 r = rolling_spring_rate(a_i, 0.3, a_j, -0.2, n);
  EXPECT_NEAR(r.x(), 0.0, 1e-15);
  EXPECT_NEAR(r.y(), ar * 0.5, 1e-15);  // ã (Ω_i − Ω_j) t
  r = rolling_spring_rate(a_i, -0.2, a_j, 0.3, n);
  EXPECT_NEAR(r.y(), -ar * 0.5, 1e-15);
  // Equal spheres: ã = a/2.
  r = rolling_spring_rate(1.0, 1.0, 1.0, 0.0, n);
  EXPECT_NEAR(r.y(), 0.5, 1e-15);
  // Rotated normal: along perp(n).
  const Vec2 m = unit(-1.3);
  r = rolling_spring_rate(a_i, 1.0, a_j, 0.0, m);
  EXPECT_NEAR((r - ar * perp(m)).norm(), 0.0, 1e-15);
}

TEST(RollingRate, ZeroForCoRotation) {
  EXPECT_NEAR(rolling_spring_rate(1.0, 0.7, 1.4, 0.7, unit(1.1)).norm(), 0.0, 1e-15);
  EXPECT_NEAR(rolling_spring_rate(1.4, -2.0, 1.4, -2.0, unit(-0.2)).norm(), 0.0, 1e-15);
}

// ---------------------------------------------------------------- tangency and caps

TEST(Springs, KeepTangentWhenThePairRotates) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int k = 0; k < 200; ++k) {
    const double ang = 3.2 * u(rng), rot = 0.3 * u(rng), s = u(rng);
    const Vec2 n0 = unit(ang), n1 = unit(ang + rot);
    const Vec2 xi = s * perp(n0);
    const Vec2 out = keep_tangent(xi, n1);
    EXPECT_NEAR(out.norm(), std::abs(s), 1e-14);
    EXPECT_NEAR(out.dot(n1), 0.0, 1e-14);
    EXPECT_NEAR(out.dot(perp(n1)), s, 1e-14);  // same signed component: sense kept
  }
  EXPECT_EQ(keep_tangent(Vec2::Zero(), unit(0.3)), Vec2::Zero());
  // contact_force applies it to both springs in place.
  ContactParams p;
  ContactSprings sp;
  sp.xi_t = Vec2(0, 1e-7);   // tangent for n = (1,0)
  sp.xi_r = Vec2(0, -2e-7);
  const Vec2 n1 = unit(0.2);
  contact_force(0.002, n1, 1.0, 1.4, 1.0, 1.0, sp, p);
  EXPECT_NEAR(sp.xi_t.dot(n1), 0.0, 1e-20);
  EXPECT_NEAR(sp.xi_r.dot(n1), 0.0, 1e-20);
  EXPECT_NEAR(sp.xi_t.dot(perp(n1)), 1e-7, 1e-20);
  EXPECT_NEAR(sp.xi_r.dot(perp(n1)), -2e-7, 1e-20);
}

TEST(Springs, CoulombCapNeverExceeded) {
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> u(-1, 1), pos(0.01, 2.0);
  int ncapped = 0, nfree = 0;
  for (int k = 0; k < 5000; ++k) {
    const Vec2 xi0(u(rng), u(rng));
    const double kt = pos(rng), cap = pos(rng);
    Vec2 xi = xi0;
    bool capped = false;
    const Vec2 F = coulomb_spring_force(xi, kt, cap, &capped);
    EXPECT_LE(F.norm(), cap * (1 + 1e-14));
    if (kt * xi0.norm() > cap) {
      ++ncapped;
      EXPECT_TRUE(capped);
      EXPECT_NEAR(F.norm(), cap, 1e-14 * cap);
      EXPECT_NEAR(kt * xi.norm(), cap, 1e-13 * cap);       // stored spring shortened to cap
      EXPECT_NEAR(cross(xi, xi0), 0.0, 1e-14);             // direction kept
      EXPECT_GT(xi.dot(xi0), 0.0);
      EXPECT_NEAR((F + cap * xi0 / xi0.norm()).norm(), 0.0, 1e-13 * cap);
      EXPECT_NEAR((F + kt * xi).norm(), 0.0, 1e-13 * cap);  // consistent with new spring
    } else {
      ++nfree;
      EXPECT_FALSE(capped);
      EXPECT_EQ(xi, xi0);
      EXPECT_NEAR((F + kt * xi0).norm(), 0.0, 1e-15);
    }
  }
  EXPECT_GT(ncapped, 500);
  EXPECT_GT(nfree, 500);
}

TEST(Springs, ZeroFrictionGivesZeroForceAndSpring) {
  ContactParams p;
  ContactSprings sp;
  sp.xi_t = Vec2(0, 1e-4);
  sp.xi_r = Vec2(0, 1e-4);
  const auto c = contact_force(0.001, Vec2(1, 0), 1.0, 1.4, 0.0, 0.0, sp, p);
  EXPECT_EQ(c.Ft, Vec2::Zero());
  EXPECT_EQ(c.Fr, Vec2::Zero());
  EXPECT_EQ(sp.xi_t, Vec2::Zero());
  EXPECT_EQ(sp.xi_r, Vec2::Zero());
  EXPECT_EQ(c.torque_i, 0.0);
  EXPECT_EQ(c.torque_j, 0.0);
  EXPECT_GT(c.Fn.norm(), 0.0);
}

TEST(Springs, CapsInContactForceUseMuTimesNormalForce) {
  ContactParams p;
  const Vec2 n = unit(0.5);
  ContactSprings sp;
  sp.xi_t = 1.0 * perp(n);   // huge: both springs capped
  sp.xi_r = -1.0 * perp(n);
  const double mu_s = 0.8, mu_r = 0.3;
  const auto c = contact_force(0.001, n, 1.0, 1.4, mu_s, mu_r, sp, p);
  const double fn = p.kn * std::pow(0.004, 1.5), kt = (2.0 / 7.0) * fn / 0.004;
  EXPECT_TRUE(c.sliding_capped);
  EXPECT_TRUE(c.rolling_capped);
  EXPECT_NEAR(c.Fn.norm(), fn, 1e-12 * fn);
  EXPECT_NEAR((c.Ft + mu_s * fn * perp(n)).norm(), 0.0, 1e-12 * fn);
  EXPECT_NEAR((c.Fr - mu_r * fn * perp(n)).norm(), 0.0, 1e-12 * fn);
  EXPECT_NEAR(kt * sp.xi_t.norm(), mu_s * fn, 1e-12 * fn);
  EXPECT_NEAR(kt * sp.xi_r.norm(), mu_r * fn, 1e-12 * fn);
  // Below the cap nothing is clipped.
  ContactSprings small;
  small.xi_t = 0.5 * mu_s * fn / kt * perp(n);
  const auto c2 = contact_force(0.001, n, 1.0, 1.4, mu_s, mu_r, small, p);
  EXPECT_FALSE(c2.sliding_capped);
  EXPECT_NEAR(c2.Ft.norm(), 0.5 * mu_s * fn, 1e-12 * fn);
}

TEST(ContactForce, ZeroWhenOpen) {
  ContactParams p;
  ContactSprings sp;
  sp.xi_t = Vec2(0, 1e-3);
  sp.xi_r = Vec2(0, 1e-3);
  for (double h : {0.005, 0.0051, 0.1}) {
    const auto c = contact_force(h, Vec2(1, 0), 1.0, 1.4, 1.0, 0.5, sp, p);
    EXPECT_EQ(c.Fn, Vec2::Zero());
    EXPECT_EQ(c.Ft, Vec2::Zero());
    EXPECT_EQ(c.Fr, Vec2::Zero());
    EXPECT_EQ(c.torque_i, 0.0);
    EXPECT_EQ(c.torque_j, 0.0);
    EXPECT_FALSE(c.sliding_capped);
    EXPECT_FALSE(c.rolling_capped);
  }
}

// ---------------------------------------------------------------- torques

TEST(Torques, SlidingTorqueUsesEachRadius) {
  ContactParams p;
  const Vec2 n(1, 0);
  const double a_i = 1.0, a_j = 1.4;
  ContactSprings sp;
  sp.xi_t = Vec2(0, 1e-7);  // uncapped
  const auto c = contact_force(0.002, n, a_i, a_j, 1.0, 0.5, sp, p);
  const double kt = (2.0 / 7.0) * p.kn * std::sqrt(0.003);
  const double F = -kt * 1e-7;  // F^t_y on i
  EXPECT_NEAR(c.Ft.y(), F, 1e-12 * std::abs(F));
  EXPECT_EQ(c.Fr, Vec2::Zero());
  // n × F^t = (1,0,0) × (0,F,0) = F ẑ.
  EXPECT_NEAR(c.torque_i, a_i * F, 1e-12 * std::abs(F));
  EXPECT_NEAR(c.torque_j, a_j * F, 1e-12 * std::abs(F));
}

TEST(Torques, RollingTorqueIsEqualAndOpposite) {
  ContactParams p;
  const Vec2 n = unit(-0.8);
  const double a_i = 1.4, a_j = 1.0, ar = reduced(a_i, a_j);
  ContactSprings sp;
  sp.xi_r = 3e-8 * perp(n);  // uncapped, no sliding spring
  const auto c = contact_force(0.001, n, a_i, a_j, 1.0, 0.5, sp, p);
  const double kt = (2.0 / 7.0) * p.kn * std::sqrt(0.004);
  EXPECT_EQ(c.Ft, Vec2::Zero());
  EXPECT_NEAR((c.Fr + kt * 3e-8 * perp(n)).norm(), 0.0, 1e-12 * kt * 3e-8);
  const double expected = ar * cross3z(n, c.Fr);  // = −ã k_t ξ
  EXPECT_NEAR(expected, -ar * kt * 3e-8, 1e-12 * kt * 3e-8);
  EXPECT_NEAR(c.torque_i, expected, 1e-12 * std::abs(expected));
  EXPECT_NEAR(c.torque_j, -expected, 1e-12 * std::abs(expected));
  EXPECT_NEAR(c.torque_i + c.torque_j, 0.0, 1e-14 * std::abs(expected));
}

TEST(Torques, AngularMomentumBalanceAboutContactPoint) {
  // With the lever arms a_i, a_j the torque about the contact point c = R_i + a_i n vanishes:
  // T_i + T_j + (R_i − c) × F_i + (R_j − c) × F_j = 0, F_i = Fn + Ft = −F_j.
  ContactParams p;
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int k = 0; k < 500; ++k) {
    const Vec2 n = unit(3.2 * u(rng));
    const double a_i = 1.0 + 0.4 * (u(rng) > 0), a_j = 1.0 + 0.4 * (u(rng) > 0);
    ContactSprings sp;
    sp.xi_t = 1e-5 * u(rng) * perp(n);
    sp.xi_r = 1e-5 * u(rng) * perp(n);
    const auto c = contact_force(0.004 * u(rng), n, a_i, a_j, 1.0, 0.5, sp, p);
    const Vec2 Fi = c.Fn + c.Ft;
    const double total = c.torque_i + c.torque_j + cross3z(-a_i * n, Fi) + cross3z(a_j * n, -Fi);
    const double scale = (a_i + a_j) * (c.Fn.norm() + c.Ft.norm());
    EXPECT_NEAR(total, 0.0, 1e-13 * scale);
    EXPECT_NEAR(c.torque_i + c.torque_j, (a_i + a_j) * cross3z(n, c.Ft), 1e-13 * scale);
  }
}

TEST(Torques, FrictionDissipates) {
  // Power of the contact on the pair: P = F^t·(U_i − U_j) + T_i Ω_i + T_j Ω_j. It equals
  // F^t·(sliding rate) + F^r·(rolling rate) and is ≤ 0 when springs grow from zero along their
  // rates (capped or not).
  ContactParams p;
  std::mt19937 rng(29);
  std::uniform_real_distribution<double> u(-1, 1);
  int ncapped = 0, nfree = 0;
  for (int k = 0; k < 500; ++k) {
    const Vec2 n = unit(3.2 * u(rng));
    const double a_i = 1.0 + 0.4 * (u(rng) > 0), a_j = 1.4 - 0.4 * (u(rng) > 0);
    const Vec2 Ui(u(rng), u(rng)), Uj(u(rng), u(rng));
    const double wi = u(rng), wj = u(rng);
    const Vec2 ws = sliding_spring_rate(Ui - Uj, a_i, wi, a_j, wj, n);
    const Vec2 wr = rolling_spring_rate(a_i, wi, a_j, wj, n);
    const double dt = (k % 2) ? 1e-6 : 1.0;  // small: uncapped; large: capped
    ContactSprings sp;
    sp.xi_t = ws * dt;
    sp.xi_r = wr * dt;
    const auto c = contact_force(0.002, n, a_i, a_j, 1.0, 0.5, sp, p);
    (c.sliding_capped ? ncapped : nfree)++;
    const double P = c.Ft.dot(Ui - Uj) + c.torque_i * wi + c.torque_j * wj;
    const double scale = (c.Ft.norm() + c.Fr.norm()) * (ws.norm() + wr.norm() + 1);
    EXPECT_NEAR(P, c.Ft.dot(ws) + c.Fr.dot(wr), 1e-12 * scale);
    EXPECT_LE(c.Ft.dot(ws), 1e-15 * scale);
    EXPECT_LE(c.Fr.dot(wr), 1e-15 * scale);
    EXPECT_LE(P, 1e-15 * scale);
    // Sliding alone: force antiparallel to the slip.
    EXPECT_NEAR(c.Ft.dot(ws), -c.Ft.norm() * ws.norm(), 1e-12 * scale);
  }
  EXPECT_GT(ncapped, 100);
  EXPECT_GT(nfree, 100);
}
