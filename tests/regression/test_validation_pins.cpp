// Pinned physics (issue 8): small runs whose outcome is known from the validation campaign and
// from seed-to-seed scatter, so that a change that moves the physics cannot pass silently.
// Tolerances reflect statistical error, not round-off: a run is chaotic, and another compiler
// or BLAS gives another trajectory with the same statistics.
#include <gtest/gtest.h>

#include "cli_support.hpp"

#include <cstdlib>
#include <regex>
#include <string>

namespace {

using thicken_test::Result;
using thicken_test::thicken_exe;

double printed(const std::string& output, const std::string& name) {
  std::smatch m;
  if (!std::regex_search(output, m, std::regex(name + " = ([-0-9.eE+]+)"))) return -1;
  return std::stod(m[1]);
}

// N = 128, φ = 0.70, σ̃ = 10, μ_s = 1, μ_r = 0 to strain 1 (steady from 0.3): seeds 1, 2, 3
// gave η_r = 111.8, 107.1, 102.1 (2026-12-16, commit of this test); mean 107, scatter 4.5 %.
// The band ±20 % (≈ 4 standard deviations) fails for a wrong factor 2 in any stress term.
TEST(ValidationPins, FlowingFrictionalSuspensionViscosity) {
  thicken_test::drop_mpi_environment();
  const std::string dir = thicken_test::make_temp_dir("thicken_pin");
  ASSERT_FALSE(dir.empty());
  const Result r = thicken_test::run_thicken(
      dir, thicken_exe(), "run -N 128 -phi 0.70 -stress 10 -mu_s 1 -mu_r 0 -strain 1 -steady_from 0.3 -seed 1 -output a",
      dir + "/a.log");
  ASSERT_EQ(r.status, 0) << r.output;
  const double eta = printed(r.output, "eta_r");
  std::printf("[measured] eta_r = %.4g (pinned 107 +- 20 %%)\n", eta);
  EXPECT_GT(eta, 0.8 * 107);
  EXPECT_LT(eta, 1.2 * 107);
  EXPECT_EQ(std::system(("rm -rf '" + dir + "'").c_str()), 0);
}

// Above the frictional jamming point (the campaign's μ_r = 0 runs jam from φ = 0.76 at
// σ̃ ≥ 10 at this N), rolling friction μ_r = 0.3 at φ = 0.80 arrests within strain 0.3
// (it did at strain 0.009 for seed 1).
TEST(ValidationPins, DenseRollingFrictionStateJams) {
  thicken_test::drop_mpi_environment();
  const std::string dir = thicken_test::make_temp_dir("thicken_pin");
  ASSERT_FALSE(dir.empty());
  const Result r = thicken_test::run_thicken(
      dir, thicken_exe(), "run -N 128 -phi 0.80 -stress 10 -mu_s 1 -mu_r 0.3 -strain 0.3 -output j", dir + "/j.log");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("JAMMED"), std::string::npos) << r.output;
  EXPECT_EQ(std::system(("rm -rf '" + dir + "'").c_str()), 0);
}

}  // namespace
