// Tests of the isolated-sphere drag (model.md §3). Code units: 6πη0 = 1.
#include "thicken/drag.hpp"
#include "thicken/types.hpp"

#include <gtest/gtest.h>

using namespace thicken;

TEST(Drag, ClosedFormsInCodeUnits) {
  EXPECT_NEAR(drag_translation(1.0), 1.0, 1e-15);
  EXPECT_NEAR(drag_translation(1.4), 1.4, 1e-15);
  EXPECT_NEAR(drag_rotation(1.0), 4.0 / 3.0, 1e-15);
  EXPECT_NEAR(drag_rotation(1.4), (4.0 / 3.0) * 2.744, 1e-14);
  EXPECT_NEAR(isolated_stresslet_xy(1.0), 5.0 / 9.0, 1e-15);
  EXPECT_NEAR(isolated_stresslet_xy(1.4), (5.0 / 9.0) * 2.744, 1e-14);
}

TEST(Drag, DimensionalFormsWithEta0) {
  // 6πη0 a, 8πη0 a³, (20/3)πη0 a³ E_xy with E_xy = 1/2 per unit γ̇; η0 = 1/(6π) in code units.
  for (double a : {1.0, 1.4, 0.37}) {
    EXPECT_NEAR(drag_translation(a), 6 * kPi * kEta0 * a, 1e-14);
    EXPECT_NEAR(drag_rotation(a), 8 * kPi * kEta0 * a * a * a, 1e-14);
    EXPECT_NEAR(isolated_stresslet_xy(a), (20.0 / 3.0) * kPi * kEta0 * a * a * a * 0.5, 1e-14);
  }
}

TEST(Drag, DiluteStressIsEinsteinForTheMonolayerSlab) {
  // N isolated spheres of radius 1.4 in area A: the particle σ_xy/γ̇ = Σ S_xy / A, and with
  // ℓ_z = a_s = 1 the viscosity increment 6π Σ S_xy /(A γ̇) is Einstein's (5/2) φ_3D with
  // φ_3D = N (4/3)π a³ / (A ℓ_z).
  const double a = 1.4, A = 1000.0;
  const int N = 7;
  const double eta_inc = 6 * kPi * N * isolated_stresslet_xy(a) / A;
  const double phi3 = N * (4.0 / 3.0) * kPi * a * a * a / A;
  EXPECT_NEAR(eta_inc, 2.5 * phi3, 1e-14);
  EXPECT_NEAR(eta_inc, 0.2011457, 1e-7);  // 6π·7·(5/9)·2.744/1000
}
