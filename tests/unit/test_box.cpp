#include "thicken/box.hpp"
#include <gtest/gtest.h>
#include <random>

using namespace thicken;

namespace {
Box sheared_box(double strain) {
  Box b;
  b.Lx = 10;
  b.Ly = 8;
  b.strain = strain;
  return b;
}
}  // namespace

TEST(Box, OffsetIsStrainTimesLyModuloLx) {
  EXPECT_NEAR(sheared_box(0.5).offset(), 4.0, 1e-14);
  EXPECT_NEAR(sheared_box(3.0).offset(), 4.0, 1e-12);  // 24 mod 10
  EXPECT_NEAR(sheared_box(-0.5).offset(), 6.0, 1e-14);
}

TEST(Box, MinimumImageAcrossLeesEdwardsBoundary) {
  const Box b = sheared_box(0.25);  // Δx = 2
  // j near the bottom, i near the top: the nearest image of j is the one above, shifted +Δx.
  const Vec2 ri(5.0, 7.8), rj(3.5, 0.1);
  const auto s = b.separation(ri, rj);
  EXPECT_EQ(s.ky, 1);
  EXPECT_NEAR(s.d.x(), 3.5 + 2.0 - 5.0, 1e-14);
  EXPECT_NEAR(s.d.y(), 0.1 + 8.0 - 7.8, 1e-14);
  // Seen from j the separation is reversed and uses the image below.
  const auto r = b.separation(rj, ri);
  EXPECT_EQ(r.ky, -1);
  EXPECT_NEAR(r.d.x(), -s.d.x(), 1e-14);
  EXPECT_NEAR(r.d.y(), -s.d.y(), 1e-14);
}

TEST(Box, MinimumImageIsShortestOverImages) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  for (int t = 0; t < 2000; ++t) {
    Box b = sheared_box(3 * u(rng));
    Vec2 ri(b.Lx * u(rng), b.Ly * u(rng)), rj(b.Lx * u(rng), b.Ly * u(rng));
    double best = 1e300;
    for (int ky = -2; ky <= 2; ++ky)
      for (int kx = -3; kx <= 3; ++kx) {
        Vec2 img = rj + Vec2(ky * b.offset() + kx * b.Lx, ky * b.Ly);
        best = std::min(best, (img - ri).norm());
      }
    // The y-image is chosen by |dy| first; for these boxes it is then the shortest one unless
    // the x extent dominates, which a nearest-image search over dy never needs (r < L/2).
    const double d = b.separation(ri, rj).d.norm();
    if (best < 0.5 * std::min(b.Lx, b.Ly)) {
      EXPECT_NEAR(d, best, 1e-12);
    }
  }
}

TEST(Box, WrapAcrossTopShiftsPositionAndVelocity) {
  const Box b = sheared_box(0.25);  // Δx = 2
  const double rate = 0.3;
  Vec2 r(1.0, 8.1), U(rate * 8.1 + 0.05, -0.02);  // absolute velocity
  b.wrap(r, U, rate);
  EXPECT_NEAR(r.y(), 0.1, 1e-14);
  EXPECT_NEAR(r.x(), 1.0 - 2.0 + 10.0, 1e-14);
  EXPECT_NEAR(U.x(), rate * 0.1 + 0.05, 1e-14);  // non-affine part kept
  EXPECT_NEAR(U.y(), -0.02, 1e-14);
  // Downward crossing is the inverse.
  Vec2 r2(9.0, -0.1), U2(rate * -0.1, 0.0);
  b.wrap(r2, U2, rate);
  EXPECT_NEAR(r2.y(), 7.9, 1e-14);
  EXPECT_NEAR(r2.x(), 9.0 + 2.0 - 10.0, 1e-14);
  EXPECT_NEAR(U2.x(), rate * 7.9, 1e-14);
}

TEST(Box, AffineVelocityIsContinuousAcrossTheBoundary) {
  // The image of a particle just below the top, seen from just above the bottom, moves
  // with the affine velocity at its image position: u∞(y − L_y) + γ̇ L_y = u∞(y).
  const Box b = sheared_box(0.7);
  const double rate = 1.7;
  const Vec2 top(4.0, 7.99), bottom(4.0 - b.offset() + 10.0, 0.01);
  const auto s = b.separation(bottom, top);  // image of top below the box
  ASSERT_EQ(s.ky, -1);
  const Vec2 u_image = Box::affine_velocity(top, rate) + s.ky * rate * b.Ly * Vec2::UnitX();
  const Vec2 u_expected = Box::affine_velocity(bottom + s.d, rate);
  EXPECT_NEAR(u_image.x(), u_expected.x(), 1e-13);
}
