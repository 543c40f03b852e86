// Screened repulsion (model.md §6).
#include "thicken/repulsion.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace thicken;

TEST(Repulsion, ValueAndDecayLength) {
  RepulsionParams p;  // F0 = 1, λ_D = 0.05, h_cut = 0.3
  const Vec2 n(0.6, -0.8);
  EXPECT_NEAR((repulsion_force(0.05, n, p) + std::exp(-1.0) * n).norm(), 0.0, 1e-15);
  EXPECT_NEAR((repulsion_force(0.1, n, p) + std::exp(-2.0) * n).norm(), 0.0, 1e-15);
  EXPECT_NEAR((repulsion_force(0.2, n, p) + std::exp(-4.0) * n).norm(), 0.0, 1e-15);
  EXPECT_NEAR(repulsion_force(0.1, n, p).norm(), 0.1353352832366127, 1e-15);
  p.F0 = 3.0;
  p.lambda_D = 0.1;
  EXPECT_NEAR((repulsion_force(0.1, n, p) + 3.0 * std::exp(-1.0) * n).norm(), 0.0, 1e-15);
}

TEST(Repulsion, PushesIAwayFromJ) {
  RepulsionParams p;
  const Vec2 n(std::cos(2.0), std::sin(2.0));
  const Vec2 F = repulsion_force(0.02, n, p);
  EXPECT_LT(F.dot(n), 0.0);
  EXPECT_NEAR(F.dot(n), -F.norm(), 1e-15);
}

TEST(Repulsion, TruncatedBeyondCutoff) {
  RepulsionParams p;
  const Vec2 n(1, 0);
  EXPECT_NEAR(repulsion_force(0.3, n, p).x(), -std::exp(-6.0), 1e-15);  // h ≤ h_cut included
  EXPECT_EQ(repulsion_force(0.3 + 1e-9, n, p), Vec2::Zero());
  EXPECT_EQ(repulsion_force(0.5, n, p), Vec2::Zero());
  p.h_cut = 0.1;
  EXPECT_EQ(repulsion_force(0.15, n, p), Vec2::Zero());
  EXPECT_NEAR(repulsion_force(0.1, n, p).x(), -std::exp(-2.0), 1e-15);
}

TEST(Repulsion, GapFloor) {
  RepulsionParams p;  // h_min = 1e-5
  const Vec2 n(0, 1);
  const double f = std::exp(-1e-5 / 0.05);
  for (double h : {1e-5, 0.0, -0.003, -1.0}) EXPECT_NEAR(repulsion_force(h, n, p).y(), -f, 1e-15);
  EXPECT_NEAR(repulsion_force(2e-5, n, p).y(), -std::exp(-2e-5 / 0.05), 1e-15);
  EXPECT_LT(repulsion_force(2e-5, n, p).norm(), f);
}
