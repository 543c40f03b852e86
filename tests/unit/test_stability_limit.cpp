// The stability limit of the time step learnt from rejected Heun predictors
// (include/integrate/thicken/dynamics.hpp, StabilityLimit; docs/numerics.md, "Stability control").
#include "thicken/dynamics.hpp"
#include <gtest/gtest.h>

using thicken::StabilityLimit;

// No rejection yet: no limit.
TEST(StabilityLimit, UnboundedUntilAPredictorIsRejected) {
  StabilityLimit s;
  s.accepted(1e-3, false);
  EXPECT_EQ(s.cap(), HUGE_VAL);
  EXPECT_EQ(s.failed(), HUGE_VAL);
}

// A rejection at dt caps the step at the accepted dt/2; the cap then grows by 20 % per step up
// to 0.8 of the failed dt, and creeps on by 2 % per step above it.
TEST(StabilityLimit, GrowsBackToBelowTheFailedStepThenCreeps) {
  StabilityLimit s;
  s.rejected(1.0);
  s.accepted(0.5, true);
  EXPECT_DOUBLE_EQ(s.cap(), 0.5);
  EXPECT_DOUBLE_EQ(s.failed(), 1.0);
  s.accepted(0.5, false);
  EXPECT_DOUBLE_EQ(s.cap(), 0.6);
  s.accepted(0.6, false);
  EXPECT_DOUBLE_EQ(s.cap(), 0.72);
  s.accepted(0.72, false);
  EXPECT_DOUBLE_EQ(s.cap(), 0.8);  // 0.864 would pass 0.8 of the failed step
  s.accepted(0.8, false);
  EXPECT_DOUBLE_EQ(s.cap(), 0.8 * 1.02);
  // An accepted step beyond the failed one forgets it: growth by 20 % again.
  s.accepted(1.05, false);
  EXPECT_EQ(s.failed(), HUGE_VAL);
  EXPECT_DOUBLE_EQ(s.cap(), 0.8 * 1.02 * 1.2);
}

// A checkpoint restores both numbers.
TEST(StabilityLimit, RestoresCapAndFailedStep) {
  StabilityLimit s;
  s.restore(0.3, 0.7);
  EXPECT_DOUBLE_EQ(s.cap(), 0.3);
  EXPECT_DOUBLE_EQ(s.failed(), 0.7);
}
