// Pinned physics: small runs whose outcome is known from the validation campaign and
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

// Runs one `thicken run` (N = 128, μ_s = 1) in a fresh directory, and `thicken analyze` from
// strain `analyze_from` if that is given; returns their output.
std::string run_pin(const std::string& options, const std::string& analyze_from = "") {
  thicken_test::drop_mpi_environment();
  const std::string dir = thicken_test::make_temp_dir("thicken_pin");
  EXPECT_FALSE(dir.empty());
  Result r = thicken_test::run_thicken(dir, thicken_exe(), "run -N 128 -mu_s 1 " + options + " -output a",
                                       dir + "/a.log");
  EXPECT_EQ(r.status, 0) << r.output;
  std::string out = r.output;
  if (!analyze_from.empty()) {
    r = thicken_test::run_thicken(dir, thicken_exe(), "analyze a.h5 -from_strain " + analyze_from, dir + "/b.log");
    EXPECT_EQ(r.status, 0) << r.output;
    out += r.output;
  }
  EXPECT_EQ(std::system(("rm -rf '" + dir + "'").c_str()), 0);
  return out;
}

// Shear thickening across the study's stresses, σ̃ in σ0 = F0/(6π a_s). N = 128, φ = 0.70,
// μ_r = 0, strain 1 (steady from 0.3); seeds 1, 2, 3 gave η_r = 105.1, 104.8, 97.2 at σ̃ = 100
// (mean 102, scatter 4 %) and 24.4, 26.3, 23.5 at σ̃ = 1 (mean 24.7, 6 %). The bands ±20 %
// (≈ 4 standard deviations) fail for a factor 2 in any stress term, and for a lost 6π in the
// stress unit: σ̃ = 1 read as 1 F0/a_s (σ̃ = 18.8) is most of the way up the thickening curve.
TEST(ValidationPins, FrictionalSuspensionThickensFromStress1To100) {
  const std::string common = "-phi 0.70 -mu_r 0 -strain 1 -steady_from 0.3 -seed 1";
  const double high = printed(run_pin(common + " -stress 100"), "eta_r");
  const double low = printed(run_pin(common + " -stress 1"), "eta_r");
  std::printf("[measured] eta_r = %.4g at stress 100 (pinned 102 +- 20 %%), %.4g at stress 1 (pinned 24.7 +- 20 %%)\n",
              high, low);
  EXPECT_GT(high, 0.8 * 102);
  EXPECT_LT(high, 1.2 * 102);
  EXPECT_GT(low, 0.8 * 24.7);
  EXPECT_LT(low, 1.2 * 24.7);
}

// At σ̃ = 1 the repulsion keeps most contacts open: μ_r = 0.5 at φ = 0.78 (jammed at every
// stress of F0/a_s ≥ 1) flows. Seeds 1, 2, 3 to strain 1: η_r = 100, 84, 127, Z = 0.20, 0.13,
// 0.12 contacts per particle over strain 0.3–1.
TEST(ValidationPins, RollingFrictionFlowsAtTheLowestStress) {
  const std::string out = run_pin("-phi 0.78 -stress 1 -mu_r 0.5 -strain 1 -steady_from 0.3 -seed 1", "0.3");
  EXPECT_EQ(out.find("JAMMED"), std::string::npos) << out;
  const double eta = printed(out, "eta_r"), z = printed(out, "Z");
  std::printf("[measured] phi 0.78, stress 1, mu_r 0.5: eta_r = %.4g (seeds gave 84-127), Z = %.3g\n", eta, z);
  EXPECT_GT(eta, 40);
  EXPECT_LT(eta, 300);
  EXPECT_GE(z, 0.0);
  EXPECT_LT(z, 0.5) << "few contacts: at sigma~ = 1 the repulsion holds most pairs apart";
}

// Above the frictional jamming point, rolling friction μ_r = 0.3 at φ = 0.80 and σ̃ = 100
// arrests within strain 0.3 (seeds 1, 2, 3 at strain 0.009, 0.012, 0.022).
TEST(ValidationPins, DenseRollingFrictionStateJams) {
  const std::string out = run_pin("-phi 0.80 -stress 100 -mu_r 0.3 -strain 0.3");
  EXPECT_NE(out.find("JAMMED"), std::string::npos) << out;
}

}  // namespace
