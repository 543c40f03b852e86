#include "thicken/packing.hpp"
#include "thicken/pairs.hpp"
#include <gtest/gtest.h>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>

using namespace thicken;

namespace {

int count_radius(const Packing& p, double a) {
  int n = 0;
  for (double r : p.radius) n += (r == a);
  return n;
}

// Reference species count for the area mixture, by direct search over all counts.
int area_large_reference(int N, double as, double al, double f) {
  int best = 0;
  double err = 1e300;
  for (int n = 0; n <= N; ++n) {
    const double fa = n * al * al / (n * al * al + (N - n) * as * as);
    if (std::abs(fa - f) < err) {
      err = std::abs(fa - f);
      best = n;
    }
  }
  return best;
}

void expect_inside(const Packing& p) {
  for (const Vec2& r : p.pos) {
    ASSERT_GE(r.x(), 0);
    ASSERT_LT(r.x(), p.box.Lx);
    ASSERT_GE(r.y(), 0);
    ASSERT_LT(r.y(), p.box.Ly);
  }
}

// Asserts that the request is refused with a std::runtime_error whose message contains `word`.
void expect_refused(const PackingRequest& req, const std::string& word) {
  try {
    make_packing(req);
    ADD_FAILURE() << "request was accepted; expected a refusal mentioning '" << word << "'";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(word), std::string::npos) << e.what();
  }
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

TEST(Packing, AreaFractionIsExactForManyRequests) {
  int checked = 0;
  for (int N : {40, 200, 401})
    for (double phi : {0.3, 0.6, 0.8})
      for (double aspect : {1.0, 0.5, 2.0})
        for (Mixture mix : {Mixture::number, Mixture::area}) {
          PackingRequest req;
          req.N = N;
          req.phi = phi;
          req.aspect = aspect;
          req.mixture = mix;
          req.seed = 7 + N;
          const Packing p = make_packing(req);
          ASSERT_EQ(static_cast<int>(p.pos.size()), N);
          ASSERT_EQ(static_cast<int>(p.radius.size()), N);
          EXPECT_NEAR(area_fraction(p.box, p.radius) / phi, 1.0, 1e-12)
              << "N " << N << " phi " << phi << " aspect " << aspect;
          EXPECT_NEAR(p.box.Ly / p.box.Lx, aspect, 1e-12 * aspect);
          EXPECT_EQ(p.box.strain, 0.0);
          EXPECT_GE(min_surface_gap(p.box, p.pos, p.radius), req.min_gap);
          ++checked;
        }
  EXPECT_EQ(checked, 54);
}

TEST(Packing, RadiiAreExactlyTheTwoSpecies) {
  PackingRequest req;
  req.N = 300;
  req.a_small = 0.9;
  req.a_large = 1.3;
  const Packing p = make_packing(req);
  for (double a : p.radius) EXPECT_TRUE(a == 0.9 || a == 1.3) << a;
}

TEST(Packing, NumberMixtureCounts) {
  struct Case { int N; double f; int expect; };
  for (const Case c : {Case{400, 0.5, 200}, Case{401, 0.5, 201}, Case{1000, 0.3, 300},
                       Case{250, 0.0, 0}, Case{250, 1.0, 250}, Case{333, 0.25, 83}}) {
    EXPECT_EQ(large_count(c.N, 1.0, 1.4, c.f, Mixture::number), c.expect) << c.N << " " << c.f;
    PackingRequest req;
    req.N = c.N;
    req.large_fraction = c.f;
    req.phi = 0.7;
    const Packing p = make_packing(req);
    EXPECT_EQ(count_radius(p, req.a_large), c.expect);
    EXPECT_EQ(count_radius(p, req.a_small), c.N - c.expect);
  }
}

TEST(Packing, AreaMixtureCounts) {
  // 50:50 by area with a_l = 1.4: n = N / (1 + 1.96) → 337.8 for N = 1000.
  EXPECT_EQ(large_count(1000, 1.0, 1.4, 0.5, Mixture::area), 338);
  for (int N : {100, 257, 1000})
    for (double f : {0.2, 0.5, 0.8})
      EXPECT_EQ(large_count(N, 1.0, 1.4, f, Mixture::area), area_large_reference(N, 1.0, 1.4, f));

  PackingRequest req;
  req.N = 500;
  req.mixture = Mixture::area;
  req.large_fraction = 0.6;
  const Packing p = make_packing(req);
  const int nl = count_radius(p, req.a_large);
  EXPECT_EQ(nl, area_large_reference(500, 1.0, 1.4, 0.6));
  EXPECT_EQ(count_radius(p, req.a_small), 500 - nl);
  double large_area = 0, total = 0;
  for (double a : p.radius) {
    total += a * a;
    if (a == req.a_large) large_area += a * a;
  }
  // Within half of one particle's share of the area of the target.
  EXPECT_NEAR(large_area / total, 0.6, 0.5 * 1.96 / total);
}

class PackingGap : public ::testing::TestWithParam<double> {};

TEST_P(PackingGap, EveryGapAtLeastMinGap) {
  const double phi = GetParam();
  for (unsigned seed : {1u, 2u, 3u}) {
    PackingRequest req;
    req.N = 200;
    req.phi = phi;
    req.seed = seed;
    const Packing p = make_packing(req);
    EXPECT_GE(min_surface_gap(p.box, p.pos, p.radius), req.min_gap) << "seed " << seed;
    // Independent check with the brute-force pair search.
    EXPECT_TRUE(find_pairs_brute_force(p.box, p.pos, p.radius, req.min_gap).empty());
    EXPECT_NEAR(area_fraction(p.box, p.radius), phi, 1e-12 * phi);
    expect_inside(p);
  }
}

INSTANTIATE_TEST_SUITE_P(Phi, PackingGap, ::testing::Values(0.60, 0.76, 0.82));

// Small systems jam over a wide range of φ from one random start to the next; the restarts
// must still deliver φ = 0.82 for every seed.
TEST(Packing, SmallSystemsReach082ForEverySeed) {
  for (int N : {50, 100})
    for (unsigned seed = 1; seed <= 20; ++seed) {
      PackingRequest req;
      req.N = N;
      req.phi = 0.82;
      req.seed = seed;
      const Packing p = make_packing(req);
      EXPECT_GE(min_surface_gap(p.box, p.pos, p.radius), req.min_gap) << N << " " << seed;
    }
}

TEST(Packing, OtherGapsAndAspect) {
  for (double gap : {0.0, 0.05}) {
    PackingRequest req;
    req.N = 300;
    req.phi = 0.78;
    req.aspect = 0.6;
    req.min_gap = gap;
    const Packing p = make_packing(req);
    EXPECT_GE(min_surface_gap(p.box, p.pos, p.radius), gap);
    expect_inside(p);
  }
}

TEST(Packing, Dense1000At082) {
  PackingRequest req;
  req.N = 1000;
  req.phi = 0.82;
  const auto t0 = std::chrono::steady_clock::now();
  const Packing p = make_packing(req);
  const double t = seconds_since(t0);
  std::printf("[ timing   ] N = 1000, phi = 0.82: %.2f s\n", t);
  EXPECT_GE(min_surface_gap(p.box, p.pos, p.radius), req.min_gap);
  EXPECT_NEAR(area_fraction(p.box, p.radius), 0.82, 1e-12);
  expect_inside(p);
}

// Timing only (run with --gtest_also_run_disabled_tests).
TEST(Packing, DISABLED_Large10000At078) {
  PackingRequest req;
  req.N = 10000;
  req.phi = 0.78;
  const auto t0 = std::chrono::steady_clock::now();
  const Packing p = make_packing(req);
  std::printf("[ timing   ] N = 10000, phi = 0.78: %.2f s\n", seconds_since(t0));
  EXPECT_GE(min_surface_gap(p.box, p.pos, p.radius), req.min_gap);
}

// The discs are numbered band by band (bands of height 2 a_max across y, each by x), so every
// interacting pair is at most two bands apart in the numbering. A random numbering (as before)
// puts typical pairs N/3 apart.
TEST(Packing, DiscsAreNumberedBandByBandSoNeighboursHaveNearbyIndices) {
  PackingRequest req;
  req.N = 2000;
  req.phi = 0.78;
  const Packing p = make_packing(req);
  const double height = 2 * req.a_large;
  for (std::size_t i = 1; i < p.pos.size(); ++i) {
    const double band = std::floor(p.pos[i].y() / height), before = std::floor(p.pos[i - 1].y() / height);
    ASSERT_GE(band, before) << i;
    if (band == before) {
      ASSERT_GT(p.pos[i].x(), p.pos[i - 1].x()) << i;
    }
  }
  const double bands = std::ceil(p.box.Ly / height);
  const double per_band = req.N / bands;  // discs per band, on average
  std::size_t worst = 0;
  const auto pairs = find_pairs(p.box, p.pos, p.radius, req.interaction_range);
  ASSERT_GT(pairs.size(), static_cast<std::size_t>(req.N));
  for (const auto& [i, j] : pairs) {
    // Pairs across the periodic boundary in y join the first and last bands.
    const std::size_t d = i > j ? i - j : j - i, across = req.N - d;
    worst = std::max(worst, std::min(d, across));
  }
  std::printf("[measured] N = %d: %.0f discs per band, largest index distance of a pair %zu\n", req.N, per_band,
              worst);
  EXPECT_LT(static_cast<double>(worst), 3 * per_band);
}

TEST(Packing, DeterministicForASeedDifferentForAnother) {
  PackingRequest req;
  req.N = 300;
  req.phi = 0.8;
  req.seed = 11;
  const Packing a = make_packing(req), b = make_packing(req);
  ASSERT_EQ(a.pos.size(), b.pos.size());
  for (std::size_t i = 0; i < a.pos.size(); ++i) {
    EXPECT_EQ(a.pos[i].x(), b.pos[i].x());
    EXPECT_EQ(a.pos[i].y(), b.pos[i].y());
    EXPECT_EQ(a.radius[i], b.radius[i]);
  }
  EXPECT_EQ(a.box.Lx, b.box.Lx);
  EXPECT_EQ(a.box.Ly, b.box.Ly);

  req.seed = 12;
  const Packing c = make_packing(req);
  EXPECT_EQ(c.box.Lx, a.box.Lx);  // same species counts, same box
  int same = 0;
  for (std::size_t i = 0; i < a.pos.size(); ++i) same += (a.pos[i] == c.pos[i]);
  EXPECT_EQ(same, 0);
  expect_inside(a);
  expect_inside(c);
}

TEST(Packing, BadRequestsAreRefusedClearly) {
  PackingRequest req;
  req.phi = 0.9;
  expect_refused(req, "jamming");
  req.phi = 0.84;
  expect_refused(req, "jamming");
  req.phi = 0.0;
  expect_refused(req, "phi");
  req.phi = -0.5;
  expect_refused(req, "phi");

  req = PackingRequest();
  req.N = 1;
  expect_refused(req, "at least 2");

  req = PackingRequest();
  req.a_small = -1.0;
  expect_refused(req, "positive");
  req = PackingRequest();
  req.a_large = -1.4;
  expect_refused(req, "positive");
  req = PackingRequest();
  req.a_large = 0.8;
  expect_refused(req, "smaller");
  req = PackingRequest();
  req.large_fraction = 1.5;
  expect_refused(req, "large_fraction");
  req = PackingRequest();
  req.aspect = 0;
  expect_refused(req, "aspect");
  req = PackingRequest();
  req.min_gap = -0.1;
  expect_refused(req, "min_gap");

  // φ fine, but the gap pushes the effective φ beyond jamming.
  req = PackingRequest();
  req.phi = 0.80;
  req.min_gap = 0.1;
  expect_refused(req, "min_gap");

  // A box too small for unique nearest images: 4 discs at φ = 0.8 give L ≈ 4.8 < 6.2.
  req = PackingRequest();
  req.N = 4;
  req.phi = 0.8;
  expect_refused(req, "too small");
  // Or too elongated.
  req = PackingRequest();
  req.N = 100;
  req.aspect = 20;
  expect_refused(req, "too small");
}

TEST(Packing, HelperFunctions) {
  Box box;
  box.Lx = 10;
  box.Ly = 8;
  const std::vector<double> radius{1.0, 1.4, 1.0};
  EXPECT_NEAR(area_fraction(box, radius), kPi * (1 + 1.96 + 1) / 80, 1e-15);

  // Gap across the periodic boundary: x = 0.5 and x = 9.0 are 1.5 apart through the image.
  std::vector<Vec2> pos{Vec2(0.5, 4), Vec2(9.0, 4), Vec2(5, 1)};
  // Pair 0-1: 1.5 − 2.4 = −0.9 (overlap); pair 0-2 and 1-2 far apart.
  EXPECT_NEAR(min_surface_gap(box, pos, radius), -0.9, 1e-12);
  pos[1] = Vec2(5.0, 6.0);
  // Gaps: 0-1 √24.25 − 2.4, 0-2 √29.25 − 2, and 1-2 through the y image: 3 − 2.4 = 0.6.
  EXPECT_NEAR(min_surface_gap(box, pos, radius), 0.6, 1e-12);
  // A sheared box is measured through the Lees–Edwards image.
  box.strain = 0.25;  // offset 2
  pos = {Vec2(3, 0.5), Vec2(5, 7.5), Vec2(8, 4)};
  // 0 sees 1's lower image at (5 − 2, −0.5): distance 1, gap 1 − 2.4 (unsheared: √5 − 2.4).
  EXPECT_NEAR(min_surface_gap(box, pos, radius), 1 - 2.4, 1e-12);
  EXPECT_EQ(min_surface_gap(box, {Vec2(1, 1)}, {1.0}), std::numeric_limits<double>::infinity());
}
