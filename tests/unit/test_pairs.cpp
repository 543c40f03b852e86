#include "thicken/pairs.hpp"
#include <gtest/gtest.h>
#include <random>

using namespace thicken;

namespace {
struct Config {
  Box box;
  std::vector<Vec2> pos;
  std::vector<double> radius;
};

Config random_config(unsigned seed, int n, double strain, double Lx, double Ly) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  Config c;
  c.box.Lx = Lx;
  c.box.Ly = Ly;
  c.box.strain = strain;
  for (int i = 0; i < n; ++i) {
    c.pos.emplace_back(Lx * u(rng), Ly * u(rng));
    c.radius.push_back(u(rng) < 0.5 ? 1.0 : 1.4);
  }
  return c;
}
}  // namespace

TEST(Pairs, CellListEqualsBruteForceOnRandomShearedConfigurations) {
  int total = 0;
  for (unsigned seed = 0; seed < 30; ++seed) {
    const double strain = 0.37 * seed;  // many Lees–Edwards offsets, incl. non-commensurate
    const Config c = random_config(seed, 300, strain, 31.0 + seed % 3, 27.5);
    for (double range : {0.3, 8.0}) {
      const auto fast = find_pairs(c.box, c.pos, c.radius, range);
      const auto ref = find_pairs_brute_force(c.box, c.pos, c.radius, range);
      ASSERT_EQ(fast, ref) << "seed " << seed << " range " << range;
      total += static_cast<int>(ref.size());
    }
  }
  EXPECT_GT(total, 1000);  // the test exercised real pairs
}

TEST(Pairs, FindsPairsAcrossTheLeesEdwardsBoundaryOnly) {
  Config c;
  c.box.Lx = 20;
  c.box.Ly = 20;
  c.box.strain = 0.15;  // Δx = 3
  // i at the top; j at the bottom, directly under the image shift (x_j + Δx ≈ x_i).
  c.pos = {Vec2(10.0, 19.5), Vec2(7.0, 0.6), Vec2(10.0, 0.6)};
  c.radius = {1.0, 1.0, 1.0};
  const auto pairs = find_pairs(c.box, c.pos, c.radius, 0.3);
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs[0], PairIndex(0, 1));  // not (0, 2), which would be the unsheared image
}

TEST(Pairs, SmallBoxesWithFewCellsHaveNoDuplicates) {
  const Config c = random_config(7, 12, 0.9, 7.0, 6.0);
  EXPECT_EQ(find_pairs(c.box, c.pos, c.radius, 0.5),
            find_pairs_brute_force(c.box, c.pos, c.radius, 0.5));
}
