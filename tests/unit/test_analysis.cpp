// Unit tests of the per-run analysis (include/analysis/thicken/analysis.hpp, docs/analysis.md):
// non-affine velocities across the Lees–Edwards boundary, ideal-gas g(h), velocity
// correlations of independent and identical velocities, the contact bin, block errors of
// white noise, the random-pairing friction PDF, and the cell-list pair sums against an
// all-pairs loop.
#include "thicken/analysis.hpp"
#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace thicken;

namespace {

// Uniformly random centres (overlaps allowed: an ideal gas) with a 50:50 bidisperse mix.
void random_gas(std::mt19937_64& rng, const Box& box, int n, std::vector<Vec2>& pos, std::vector<double>& radius) {
  std::uniform_real_distribution<double> ux(0, box.Lx), uy(0, box.Ly);
  pos.resize(n);
  radius.resize(n);
  for (int i = 0; i < n; ++i) {
    pos[i] = Vec2(ux(rng), uy(rng));
    radius[i] = i % 2 ? 1.4 : 1.0;
  }
}

NonAffine velocities_from(const std::vector<double>& vx, const std::vector<double>& vy, const std::vector<double>& w) {
  NonAffine v;
  v.vx = vx;
  v.vy = vy;
  v.wn = w;
  v.ux = vx;
  v.uy = vy;
  v.w = w;
  return v;
}

Box sheared_box(double Lx, double Ly, double strain) {
  Box b;
  b.Lx = Lx;
  b.Ly = Ly;
  b.strain = strain;
  return b;
}

}  // namespace

// ---------------------------------------------------------------------------------------
// Non-affine velocities

TEST(NonAffine, AffineFieldGivesZeroAcrossTheLeesEdwardsBoundary) {
  const Box box = sheared_box(10, 8, 0.37);  // offset 2.96
  const double rate = 0.8;
  // Positions at several images: below, inside, above (and beyond) the box, x outside too.
  const std::vector<Vec2> pos = {{1, 1}, {9.5, 7.9}, {3, 8.5}, {12, 17}, {-4, -0.5}, {5, -9}, {0.2, 15.99}};
  std::vector<Vec2> vel;
  std::vector<double> omega;
  for (const Vec2& r : pos) {
    vel.push_back(Box::affine_velocity(r, rate));  // u∞ at that (unwrapped) image
    omega.push_back(-0.5 * rate);                  // Ω∞ = −γ̇/2
  }
  const NonAffine v = non_affine(box, pos, vel, omega, rate, 1.0);
  for (std::size_t i = 0; i < pos.size(); ++i) {
    EXPECT_NEAR(v.ux[i], 0, 1e-12) << i;
    EXPECT_NEAR(v.uy[i], 0, 1e-12) << i;
    EXPECT_NEAR(v.w[i], 0, 1e-12) << i;
    EXPECT_NEAR(v.vx[i], 0, 1e-12) << i;
  }
  // A uniform non-affine part survives unchanged at every image and is normalised by γ̇ a_s.
  for (std::size_t i = 0; i < pos.size(); ++i) {
    vel[i] += Vec2(0.3, -0.2);
    omega[i] += 0.1;
  }
  const double a_s = 1.25;
  const NonAffine u = non_affine(box, pos, vel, omega, rate, a_s);
  for (std::size_t i = 0; i < pos.size(); ++i) {
    EXPECT_NEAR(u.ux[i], 0.3, 1e-12) << i;
    EXPECT_NEAR(u.uy[i], -0.2, 1e-12) << i;
    EXPECT_NEAR(u.w[i], 0.1, 1e-12) << i;
    EXPECT_NEAR(u.vx[i], 0.3 / (rate * a_s), 1e-12) << i;
    EXPECT_NEAR(u.vy[i], -0.2 / (rate * a_s), 1e-12) << i;
    EXPECT_NEAR(u.wn[i], 0.1 / rate, 1e-12) << i;
  }
}

TEST(NonAffine, ZeroRateGivesNaNNormalisedValues) {
  const Box box = sheared_box(10, 10, 0);
  const NonAffine v = non_affine(box, {{1, 1}}, {{0.5, 0}}, {0.0}, 0.0, 1.0);
  EXPECT_DOUBLE_EQ(v.ux[0], 0.5);
  EXPECT_TRUE(std::isnan(v.vx[0]));
  EXPECT_TRUE(std::isnan(v.wn[0]));
}

// ---------------------------------------------------------------------------------------
// Histograms and gap bins

TEST(Histogram, DensityIntegratesToTheFractionInside) {
  Histogram h(-1, 1, 10);
  for (double x : {-2.0, -1.0, -0.95, 0.0, 0.5, 0.99, 1.0, 3.0, std::nan("")}) h.add(x);
  EXPECT_EQ(h.below, 1);
  EXPECT_EQ(h.above, 1);
  EXPECT_EQ(h.invalid, 1);
  EXPECT_EQ(h.counts.front(), 2);  // −1 and −0.95
  EXPECT_EQ(h.counts.back(), 2);   // 0.99 and 1 (upper edge closed)
  double integral = 0;
  for (double d : h.density()) integral += d * h.width();
  EXPECT_NEAR(integral, 6.0 / 8.0, 1e-15);
}

TEST(GapBins, ContactBinThenUniformGridFromZero) {
  const GapBins b(0.005, 8, 80);
  EXPECT_EQ(b.size(), 81);
  EXPECT_EQ(b.bin(-0.01), 0);
  EXPECT_EQ(b.bin(0.0049), 0);
  EXPECT_EQ(b.bin(0.0051), 1);
  EXPECT_EQ(b.bin(0.0999), 1);
  EXPECT_EQ(b.bin(0.1001), 2);
  EXPECT_EQ(b.bin(7.95), 80);
  EXPECT_EQ(b.bin(8.0), -1);
  EXPECT_DOUBLE_EQ(b.lo(1), 0.005);
  EXPECT_DOUBLE_EQ(b.hi(80), 8.0);
  for (int k = 1; k < b.size(); ++k) EXPECT_DOUBLE_EQ(b.lo(k), k == 1 ? 0.005 : b.hi(k - 1));
  EXPECT_THROW(GapBins(0.2, 1, 10), std::invalid_argument);  // width 0.1 <= h_r
}

TEST(PairStatistics, IdealCountsSumToTheAnnulusOfTheRange) {
  const GapBins b(0.005, 4, 40);
  double sum = 0;
  for (int k = 0; k < b.size(); ++k) sum += ideal_pair_count(1000, 2.4, b.lo(k), b.hi(k), 500);
  EXPECT_NEAR(sum, 1000 * kPi * (6.4 * 6.4 - 2.4 * 2.4) / 500, 1e-9);
}

// ---------------------------------------------------------------------------------------
// g(h) and C(h)

// An ideal gas (independent uniform centres) has g(h) = 1 in every bin beyond contact, per
// species pair and in total; independent random velocities have C(h) = 0.
TEST(PairStatistics, IdealGasHasUnitPairCorrelationAndNoVelocityCorrelation) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> gauss(0, 1);
  const Box box = sheared_box(30, 28, 0.3);
  PairStatistics acc(GapBins(0.005, 8, 16));
  const int n = 100, samples = 400;
  std::vector<Vec2> pos;
  std::vector<double> radius;
  for (int s = 0; s < samples; ++s) {
    random_gas(rng, box, n, pos, radius);
    std::vector<double> vx(n), vy(n), w(n);
    for (int i = 0; i < n; ++i) {
      vx[i] = gauss(rng);
      vy[i] = 0.5 * gauss(rng);
      w[i] = 2 * gauss(rng);
    }
    accumulate_configuration(acc, box, pos, radius, classify_species(radius, 1.0, 1.4), velocities_from(vx, vy, w));
  }
  const Correlations c = correlations(acc);
  double worst_g = 0, worst_c = 0;
  for (int k = 1; k < acc.bins.size(); ++k) {
    for (const auto* g : {&c.g, &c.g_ss, &c.g_sl, &c.g_ll}) {
      EXPECT_NEAR((*g)[k], 1.0, 0.04) << "bin " << k << " [" << c.lo[k] << ", " << c.hi[k] << ")";
      worst_g = std::max(worst_g, std::abs((*g)[k] - 1));
    }
    for (const auto* C : {&c.C_vx, &c.C_vy, &c.C_w}) {
      EXPECT_NEAR((*C)[k], 0.0, 0.05) << "bin " << k;
      worst_c = std::max(worst_c, std::abs((*C)[k]));
    }
  }
  EXPECT_NEAR(c.mean_vx2, 1.0, 0.035);  // 5 sd of a mean of 40000 chi-square(1)
  EXPECT_NEAR(c.mean_vy2, 0.25, 0.009);
  std::printf("[measured] ideal gas, %d x %d particles: max |g - 1| = %.4f (bins >= 1, all species), "
              "max |C| = %.4f\n", samples, n, worst_g, worst_c);
}

TEST(PairStatistics, IdenticalVelocitiesCorrelateToOne) {
  std::mt19937_64 rng(3);
  const Box box = sheared_box(25, 25, 0.7);
  std::vector<Vec2> pos;
  std::vector<double> radius;
  random_gas(rng, box, 80, pos, radius);
  const std::vector<double> vx(80, 1.7), vy(80, -0.4), w(80, 2.5);
  PairStatistics acc(GapBins(0.005, 8, 80));
  accumulate_configuration(acc, box, pos, radius, classify_species(radius, 1.0, 1.4), velocities_from(vx, vy, w));
  const Correlations c = correlations(acc);
  int filled = 0;
  for (int k = 0; k < acc.bins.size(); ++k) {
    if (c.pairs[k] == 0) {
      EXPECT_TRUE(std::isnan(c.C_vx[k]));
      continue;
    }
    ++filled;
    EXPECT_NEAR(c.C_vx[k], 1.0, 1e-12) << k;
    EXPECT_NEAR(c.C_vy[k], 1.0, 1e-12) << k;
    EXPECT_NEAR(c.C_w[k], 1.0, 1e-12) << k;
  }
  EXPECT_GT(filled, 60);
}

// Pairs placed at known gaps, far from each other, one pair straddling the sheared top
// boundary: the contact bin holds exactly those with h < h_r (overlapping ones included).
TEST(PairStatistics, ContactBinCountsExactlyThePairsBelowTheRoughness) {
  const double h_r = 0.005;
  const double gaps[] = {-0.002, 0.0, 1e-4, 0.004999, 0.005001, 0.006, 0.05, 0.3, 0.0049, -1e-5};
  const Box box = sheared_box(100, 60, 0.21);  // offset 12.6
  std::vector<Vec2> pos;
  std::vector<double> radius;
  int expected = 0;
  for (int k = 0; k < 10; ++k) {
    const double ai = k % 2 ? 1.4 : 1.0, aj = k % 3 ? 1.0 : 1.4;
    const double r = ai + aj + gaps[k];
    const double th = 0.37 * k;
    Vec2 a(5 + 9.0 * k, 10 + 4.0 * (k % 3)), b = a + r * Vec2(std::cos(th), std::sin(th));
    pos.push_back(a);
    pos.push_back(b);
    radius.push_back(ai);
    radius.push_back(aj);
    expected += gaps[k] < h_r;
  }
  // Across the top boundary: i near y = L_y, j's image above, seen wrapped at the bottom
  // with x shifted back by the offset.
  {
    const double r = 2 + 0.001;
    const Vec2 a(50, 59.5), above = a + Vec2(0.6, std::sqrt(r * r - 0.36));
    Vec2 b = above;
    box.wrap(b);
    ASSERT_LT(b.y(), 5.0);
    pos.push_back(a);
    pos.push_back(b);
    radius.push_back(1);
    radius.push_back(1);
    expected += 1;
  }
  const std::size_t n = pos.size();
  for (Vec2& r : pos) box.wrap(r);
  PairStatistics acc(GapBins(h_r, 1.0, 10));
  const std::vector<double> zero(n, 0.0);
  accumulate_configuration(acc, box, pos, radius, classify_species(radius, 1.0, 1.4),
                           velocities_from(zero, zero, zero));
  EXPECT_EQ(acc.pairs[0], expected);
  EXPECT_EQ(acc.pairs[0], acc.pairs_ss[0] + acc.pairs_sl[0] + acc.pairs_ll[0]);
  // gaps 0.005001, 0.006, 0.05 fall in bin 1 = [h_r, 0.1); 0.3 in bin 3 = [0.2, 0.3) or 4.
  EXPECT_EQ(acc.pairs[1], 3);
  double total = 0;
  for (double p : acc.pairs) total += p;
  EXPECT_EQ(total, 11);
}

// The cell-list sums equal a plain all-pairs loop over the nearest Lees–Edwards image.
TEST(PairStatistics, CellListEqualsAllPairs) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> gauss(0, 1);
  const Box box = sheared_box(26, 21, 0.43);
  std::vector<Vec2> pos;
  std::vector<double> radius;
  const int n = 160;
  random_gas(rng, box, n, pos, radius);
  std::vector<double> vx(n), vy(n), w(n);
  for (int i = 0; i < n; ++i) {
    vx[i] = gauss(rng);
    vy[i] = gauss(rng);
    w[i] = gauss(rng);
  }
  const NonAffine v = velocities_from(vx, vy, w);
  const std::vector<int> sp = classify_species(radius, 1.0, 1.4);
  const GapBins bins(0.005, 7, 70);
  PairStatistics cell(bins);
  accumulate_configuration(cell, box, pos, radius, sp, v);

  // Reference: every i < j, gap by Box::separation, summed here.
  std::vector<double> pairs(bins.size(), 0), xx(bins.size(), 0), yy(bins.size(), 0), ww(bins.size(), 0),
      ll(bins.size(), 0);
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      const Vec2 d = box.separation(pos[i], pos[j]).d;
      const double h = std::sqrt(d.x() * d.x() + d.y() * d.y()) - radius[i] - radius[j];
      const int k = bins.bin(h);
      if (k < 0) continue;
      pairs[k] += 1;
      xx[k] += vx[i] * vx[j];
      yy[k] += vy[i] * vy[j];
      ww[k] += w[i] * w[j];
      ll[k] += sp[i] == kLarge && sp[j] == kLarge;
    }
  double npairs = 0;
  for (int k = 0; k < bins.size(); ++k) {
    EXPECT_EQ(cell.pairs[k], pairs[k]) << k;
    EXPECT_EQ(cell.pairs_ll[k], ll[k]) << k;
    EXPECT_NEAR(cell.vxvx[k], xx[k], 1e-12 * (1 + std::abs(xx[k]))) << k;
    EXPECT_NEAR(cell.vyvy[k], yy[k], 1e-12 * (1 + std::abs(yy[k]))) << k;
    EXPECT_NEAR(cell.ww[k], ww[k], 1e-12 * (1 + std::abs(ww[k]))) << k;
    npairs += pairs[k];
  }
  EXPECT_GT(npairs, 2000);
  std::printf("[measured] cell list vs all pairs: %.0f pairs within h < 7, identical bins\n", npairs);
}

// ---------------------------------------------------------------------------------------
// Block averages and rheology

TEST(BlockAverage, ErrorOfWhiteNoiseIsSigmaOverRootN) {
  std::mt19937_64 rng(5);
  const double sigma = 2.0;
  std::normal_distribution<double> gauss(1.0, sigma);
  const int n = 4000, trials = 400;
  std::vector<double> c(n), w(n, 1.0), x(n);
  for (int k = 0; k < n; ++k) c[k] = k;
  double mean_err2 = 0;
  for (int t = 0; t < trials; ++t) {
    double sum = 0;
    for (int k = 0; k < n; ++k) sum += x[k] = gauss(rng);
    const BlockEstimate b = block_ratio(c, w, x, {}, 8);
    ASSERT_EQ(b.block_value.size(), 8u);
    EXPECT_NEAR(b.value, sum / n, 1e-12);
    mean_err2 += b.error * b.error / trials;
  }
  const double ratio = std::sqrt(mean_err2) / (sigma / std::sqrt(double(n)));
  EXPECT_NEAR(ratio, 1.0, 0.05);
  std::printf("[measured] white noise, 8 blocks: rms block error / (sigma/sqrt n) = %.4f\n", ratio);
}

TEST(BlockAverage, RatioOfProportionalSeriesIsExact) {
  const std::vector<double> c = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9}, w = {1, 2, 1, 3, 1, 1, 2, 1, 1, 5};
  std::vector<double> a, b;
  for (double x : c) {
    b.push_back(1 + x);
    a.push_back(2.5 * (1 + x));
  }
  const BlockEstimate e = block_ratio(c, w, a, b, 4);
  EXPECT_NEAR(e.value, 2.5, 1e-14);
  EXPECT_NEAR(e.error, 0.0, 1e-14);
}

TEST(Rheology, SteadyWindowGivesStrainOverTimeAndStressOverRate) {
  TimeSeries ts;
  double t = 0, g = 0;
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> u(0.5, 1.5);
  for (int k = 0; k < 2000; ++k) {
    const double rate = g < 1 ? 2.0 : 0.5 * u(rng);  // the window starts at strain 1
    const double dt = 0.01 * u(rng);
    ts.time.push_back(t);
    ts.strain.push_back(g);
    ts.dt.push_back(dt);
    ts.shear_rate.push_back(rate);
    ts.stress_xy.push_back(10.0);
    ts.particle_xy.push_back(3.0);
    ts.sigma_xx.push_back(-4.0);
    ts.sigma_yy.push_back(-2.0);
    ts.z_net.push_back(3.5);
    t += dt;
    g += rate * dt;
  }
  const Rheology r = steady_rheology(ts, 1.0, 8);
  std::size_t k0 = 0;
  while (ts.strain[k0] < 1.0) ++k0;
  const double rate = (ts.strain.back() - ts.strain[k0]) / (ts.time.back() - ts.time[k0]);
  EXPECT_NEAR(r.mean_rate, rate, 1e-12);
  EXPECT_NEAR(r.eta_r, 10.0 / rate, 1e-9 * r.eta_r);  // stresses in σ0: η_r = σ̃/γ̇̃
  EXPECT_NEAR(r.mu, 1.0, 1e-14);          // Σ_xy / P = 3 / 3
  EXPECT_NEAR(r.pressure, 3.0, 1e-14);
  EXPECT_NEAR(r.mu_err, 0.0, 1e-14);
  EXPECT_NEAR(r.z_net, 3.5, 1e-14);
  EXPECT_GT(r.eta_r_err, 0);
  EXPECT_LT(r.eta_r_err, 0.05 * r.eta_r);
  EXPECT_GT(r.std_rate, 0.05);            // uniform on [0.25, 0.75]: std 0.144
  EXPECT_LT(r.std_rate, 0.25);
  EXPECT_EQ(r.intervals, static_cast<int>(ts.rows() - k0 - 1));
  // An empty window gives NaNs, not a crash.
  const Rheology none = steady_rheology(ts, 1e9, 8);
  EXPECT_EQ(none.intervals, 0);
  EXPECT_TRUE(std::isnan(none.eta_r));
}

TEST(FlowState, JammedFromTheFileOrFromAStalledStrain) {
  TimeSeries ts;
  for (int k = 0; k < 100; ++k) {
    ts.time.push_back(k);
    ts.strain.push_back(k < 50 ? 0.01 * k : 0.49 + 1e-9 * k);
  }
  EXPECT_TRUE(classify_flow("completed", "", ts, 1e-5).jammed);
  EXPECT_EQ(classify_flow("completed", "", ts, 1e-5).state, "jammed");
  for (int k = 50; k < 100; ++k) ts.strain[k] = 0.01 * k;
  EXPECT_EQ(classify_flow("completed", "", ts, 1e-5).state, "flowing");
  const FlowState j = classify_flow("jammed", "rate below 1e-5", ts, 1e-5);
  EXPECT_TRUE(j.jammed);
  EXPECT_EQ(j.reason, "rate below 1e-5");
  EXPECT_EQ(classify_flow("failed", "NaN", ts, 1e-5).state, "failed");
}

// ---------------------------------------------------------------------------------------
// Contact friction

// Random orientations and contact directions through the texture code of the simulator:
// the min-rule PDF and mean of model.md §5; the geometric rule against its quadrature.
TEST(Friction, SampledSin4TexturesMatchTheRandomPairingPrediction) {
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> angle(0, 2 * kPi);
  const int samples = 400000;
  for (FrictionRule rule : {FrictionRule::min, FrictionRule::geometric}) {
    for (double peak : {1.0, 0.6}) {
      Histogram h(0, peak, 50);
      double sum = 0;
      for (int s = 0; s < samples; ++s) {
        const double th = angle(rng);
        const Vec2 n(std::cos(th), std::sin(th));
        const double mi = surface_mu(Texture::sin4, 0, peak, contact_angle_i(n, angle(rng)));
        const double mj = surface_mu(Texture::sin4, 0, peak, contact_angle_j(n, angle(rng)));
        const double m = combine_friction(mi, mj, rule);
        h.add(m);
        sum += m;
      }
      const std::vector<double> d = h.density(), p = random_pairing_density(rule, peak, h);
      double chi2 = 0, integral = 0;
      for (int k = 0; k < h.bins(); ++k) {
        const double expected = p[k] * h.width() * samples;
        const double sd = std::sqrt(expected);
        EXPECT_NEAR(h.counts[k], expected, 5 * sd + 2) << to_string(rule) << " peak " << peak << " bin " << k;
        chi2 += (h.counts[k] - expected) * (h.counts[k] - expected) / std::max(expected, 1.0);
        integral += p[k] * h.width();
      }
      EXPECT_NEAR(integral, 1.0, 1e-6);
      EXPECT_LT(chi2, 100.0) << "50 bins";
      EXPECT_NEAR(sum / samples, random_pairing_mean(rule) * peak, 0.002);
      std::printf("[measured] %s rule, peak %.1f: mean %.5f (predicted %.5f), chi2 = %.1f over 50 bins\n",
                  to_string(rule), peak, sum / samples, random_pairing_mean(rule) * peak, chi2);
    }
  }
  // The exact min-rule bin average agrees with model.md's density at interior bin centres.
  Histogram layout(0, 1, 50);
  const std::vector<double> p = random_pairing_density(FrictionRule::min, 1.0, layout);
  for (int k = 5; k < 45; ++k) {
    const double centre = layout.edge(k) + 0.5 * layout.width();
    EXPECT_NEAR(p[k], min_rule_contact_pdf(centre), 0.01 * min_rule_contact_pdf(centre)) << k;
  }
}

// ---------------------------------------------------------------------------------------
// Packing for reductions

TEST(SnapshotStatistics, PackUnpackAndMergeInOrderAreExact) {
  RunInfo run;
  run.mu_r_texture = Texture::sin4;
  AnalysisOptions o;
  o.corr_range = 5;
  const AnalysisSetup setup = make_setup(o, run);
  std::mt19937_64 rng(17);
  std::normal_distribution<double> gauss(0, 1);
  std::uniform_real_distribution<double> unit(0, 1);
  std::vector<SnapshotStatistics> per;
  for (int k = 0; k < 3; ++k) {
    Snapshot s;
    s.index = k;
    s.strain = 2 + k;
    s.shear_rate = 0.3 + k;
    s.Lx = 24;
    s.Ly = 22;
    s.le_offset = 5.5 * k;
    Box box = s.box();
    random_gas(rng, box, 60, s.pos, s.radius);
    for (int i = 0; i < 60; ++i) {
      s.vel.emplace_back(gauss(rng), gauss(rng));
      s.omega.push_back(gauss(rng));
    }
    for (int c = 0; c < 20; ++c) {
      s.contact_mu_r.push_back(unit(rng));
      s.contact_mu_s.push_back(1.0);
    }
    per.push_back(analyse_snapshot(s, setup));
  }
  SnapshotStatistics copy = empty_statistics(setup);
  const std::vector<double> flat = per[1].pack();
  ASSERT_EQ(flat.size(), per[1].packed_size());
  copy.unpack(flat);
  EXPECT_EQ(copy.pack(), flat);
  const AnalysisResults r = finish_analysis(setup, TimeSeries{}, 3, per);
  EXPECT_EQ(r.snapshots.size(), 3u);
  EXPECT_EQ(r.snapshots[2].index, 2);
  EXPECT_NEAR(r.mu_s.mean, 1.0, 1e-15);
  EXPECT_EQ(r.mu_r.contacts, 60);
  EXPECT_NEAR(r.mu_r.predicted_mean, 0.5 - 2 / (kPi * kPi), 1e-15);
  EXPECT_NEAR(r.T_g, 0.5 * (r.corr.mean_vx2 + r.corr.mean_vy2), 1e-14);
  double integral = 0;
  for (double d : r.omega_pdf.density()) integral += d * r.omega_pdf.width();
  EXPECT_NEAR(integral + (r.omega_pdf.below + r.omega_pdf.above) / r.omega_pdf.total(), 1.0, 1e-14);
}
