// Unit tests of the cross-run sweep analysis (include/analysis/thicken/sweep.hpp, docs/analysis.md
// §11–§16) on synthetic data with known answers: the Maron–Pierce fit recovers φ_m and α
// from noisy η_r with honest error bars; flow curves with and without a negative slope of
// γ̇(σ̃) are told apart; matched-Δφ interpolation is exact on linear data; seed averages.
#include "thicken/sweep.hpp"
#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace thicken;

namespace {

struct Scatter {
  double mean = 0, std = 0, mean_reported = 0;
};

Scatter scatter(const std::vector<double>& v, const std::vector<double>& reported) {
  Scatter s;
  for (double x : v) s.mean += x;
  s.mean /= v.size();
  for (double x : v) s.std += (x - s.mean) * (x - s.mean);
  s.std = std::sqrt(s.std / (v.size() - 1));
  for (double x : reported) s.mean_reported += x;
  s.mean_reported /= reported.size();
  return s;
}

SweepRun make_run(const std::string& surface, double stress, double phi, double seed, double eta, double eta_err,
                  bool jammed = false) {
  SweepRun r;
  r.file = "synthetic";
  r.surface = surface;
  r.stress = stress;
  r.phi = phi;
  r.seed = seed;
  r.jammed = jammed;
  r.state = jammed ? "jammed" : "flowing";
  if (!jammed) {
    r.q["eta_r"] = {eta, eta_err};
    r.q["shear_rate"] = {stress / eta, kNaN};
    r.q["z_net"] = {2 + 10 * phi, 0.01};  // linear in φ: exact under interpolation
    r.q["mu_macro"] = {0.1 + phi, 0.01};
    r.rate_std = 0.1 * stress / eta;
  }
  return r;
}

}  // namespace

// ---------------------------------------------------------------------------------------
// Maron–Pierce

TEST(MaronPierce, ExactDataGiveTheParametersBack) {
  const std::vector<double> phi = {0.5, 0.6, 0.65, 0.7, 0.74};
  std::vector<double> eta, err;
  for (double p : phi) {
    eta.push_back(maron_pierce(p, 0.8, 2.3, 1.7));
    err.push_back(0.05 * eta.back());
  }
  MaronPierceOptions o;
  o.bootstrap = 0;
  const MaronPierceFit f = fit_maron_pierce(phi, eta, err, o);
  ASSERT_TRUE(f.ok) << f.message;
  EXPECT_EQ(f.form, "free alpha");
  EXPECT_NEAR(f.phi_m, 0.8, 1e-7);
  EXPECT_NEAR(f.alpha, 2.3, 1e-5);
  EXPECT_NEAR(f.C, 1.7, 1e-5);
  EXPECT_LT(f.chi2, 1e-12);
  EXPECT_EQ(f.n, 5);
  EXPECT_EQ(f.dof, 2);
  EXPECT_EQ(f.phi_used, phi);
  // Fixed exponent: with α = 2.3 imposed the same answer, α_err = 0.
  o.free_alpha = false;
  o.alpha = 2.3;
  const MaronPierceFit g = fit_maron_pierce(phi, eta, err, o);
  ASSERT_TRUE(g.ok);
  EXPECT_EQ(g.form, "alpha=2.3");
  EXPECT_NEAR(g.phi_m, 0.8, 1e-7);
  EXPECT_EQ(g.alpha_err, 0);
}

TEST(MaronPierce, RecoversPhiMAndAlphaFromNoisyDataWithinTheStatedErrors) {
  // φ_m = 0.80, α = 2, C = 1, 5 % lognormal noise on 7 points; 400 noise realisations.
  const double phi_m = 0.80, alpha = 2, noise = 0.05;
  const std::vector<double> phi = {0.50, 0.55, 0.60, 0.65, 0.70, 0.73, 0.76};
  std::mt19937_64 rng(7);
  std::normal_distribution<double> z(0, 1);
  MaronPierceOptions o;
  o.bootstrap = 0;
  std::vector<double> pm, pm_err, al, al_err;
  for (int trial = 0; trial < 400; ++trial) {
    std::vector<double> eta, err;
    for (double p : phi) {
      eta.push_back(maron_pierce(p, phi_m, alpha, 1.0) * std::exp(noise * z(rng)));
      err.push_back(noise * eta.back());
    }
    const MaronPierceFit f = fit_maron_pierce(phi, eta, err, o);
    ASSERT_TRUE(f.ok) << trial << ": " << f.message;
    pm.push_back(f.phi_m - phi_m);
    pm_err.push_back(f.phi_m_err);
    al.push_back(f.alpha - alpha);
    al_err.push_back(f.alpha_err);
  }
  const Scatter sp = scatter(pm, pm_err), sa = scatter(al, al_err);
  std::printf("[measured] phi_m: mean error %.2e, scatter %.2e, mean reported %.2e; "
              "alpha: mean error %.3f, scatter %.3f, mean reported %.3f\n",
              sp.mean, sp.std, sp.mean_reported, sa.mean, sa.std, sa.mean_reported);
  // The fit is unbiased to within its error bar, and the error bar is the scatter.
  EXPECT_LT(std::abs(sp.mean), sp.mean_reported);
  EXPECT_LT(std::abs(sa.mean), sa.mean_reported);
  EXPECT_NEAR(sp.mean_reported / sp.std, 1.0, 0.3);
  EXPECT_NEAR(sa.mean_reported / sa.std, 1.0, 0.3);
  EXPECT_LT(sp.std, 0.01);  // φ_m to better than a percent with 5 % noise
}

TEST(MaronPierce, BootstrapAgreesWithTheCovariance) {
  const std::vector<double> phi = {0.50, 0.55, 0.60, 0.65, 0.70, 0.73, 0.76};
  std::vector<double> eta, err;
  std::mt19937_64 rng(3);
  std::normal_distribution<double> z(0, 1);
  for (double p : phi) {
    eta.push_back(maron_pierce(p, 0.8, 2, 1) * std::exp(0.05 * z(rng)));
    err.push_back(0.05 * eta.back());
  }
  MaronPierceOptions o;
  o.bootstrap = 400;
  const MaronPierceFit f = fit_maron_pierce(phi, eta, err, o);
  ASSERT_TRUE(f.ok);
  EXPECT_NEAR(f.phi_m_err_boot / f.phi_m_err, 1.0, 0.35) << f.phi_m_err_boot << " vs " << f.phi_m_err;
}

TEST(MaronPierce, FewPointsFixAlphaAndOnePointIsNoFit) {
  MaronPierceOptions o;
  o.bootstrap = 0;
  const std::vector<double> phi = {0.6, 0.7};
  const std::vector<double> eta = {maron_pierce(0.6, 0.78, 2, 1.5), maron_pierce(0.7, 0.78, 2, 1.5)};
  const MaronPierceFit f = fit_maron_pierce(phi, eta, {0.05 * eta[0], 0.05 * eta[1]}, o);
  ASSERT_TRUE(f.ok) << f.message;
  EXPECT_EQ(f.form, "alpha=2");
  EXPECT_NE(f.message.find("alpha fixed"), std::string::npos);
  EXPECT_NEAR(f.phi_m, 0.78, 1e-7);
  EXPECT_NEAR(f.C, 1.5, 1e-5);
  EXPECT_EQ(f.dof, 0);
  EXPECT_GT(f.phi_m_err, 0);
  const MaronPierceFit one = fit_maron_pierce({0.6}, {eta[0]}, {1}, o);
  EXPECT_FALSE(one.ok);
  EXPECT_TRUE(std::isnan(one.phi_m));
}

TEST(MaronPierce, NoDivergenceIsNotAFit) {
  // η_r falling with φ has no φ_m.
  MaronPierceOptions o;
  o.bootstrap = 0;
  o.free_alpha = false;
  const MaronPierceFit f = fit_maron_pierce({0.5, 0.6, 0.7}, {10, 9, 8}, {0.5, 0.5, 0.5}, o);
  EXPECT_FALSE(f.ok);
  EXPECT_NE(f.message.find("no divergence"), std::string::npos) << f.message;
}

// ---------------------------------------------------------------------------------------
// Flow curves

TEST(FlowClass, NegativeSlopeOfTheFlowCurveIsDST) {
  // η_r ∝ σ̃^1.3 between 10 and 30: γ̇ = σ̃/(η0 η_r) falls there.
  std::vector<FlowCurvePoint> pts;
  for (auto [s, eta] : std::vector<std::pair<double, double>>{{1, 20}, {10, 22}, {30, 22 * std::pow(3.0, 1.3)}, {100, 120}}) {
    FlowCurvePoint p;
    p.stress = s;
    p.eta = eta;
    p.eta_err = 0.02 * eta;
    p.flowing = true;
    pts.push_back(p);
  }
  const FlowClass c = classify_flow_curve(pts, 0.1);
  EXPECT_EQ(c.cls, "DST") << c.reason;
  EXPECT_NEAR(c.max_slope, 1.3, 1e-12);
  ASSERT_EQ(c.slope.size(), 3u);
  // d ln γ̇/d ln σ̃ = 1 − s < 0 at the DST segment.
  EXPECT_LT(1 - c.slope[1], 0);
  // The same curve with a slope of 0.6 instead: thickening, but monotone γ̇ → CST.
  pts[2].eta = 22 * std::pow(3.0, 0.6);
  const FlowClass d = classify_flow_curve(pts, 0.1);
  EXPECT_EQ(d.cls, "CST") << d.reason;
  EXPECT_LT(d.max_slope, 1);
  EXPECT_GT(d.max_slope, 0.1);
}

TEST(FlowClass, FlatCurveIsNewtonianFallingIsThinningAllJammedIsJammed) {
  std::vector<FlowCurvePoint> pts(3);
  const double s[] = {1, 10, 100};
  for (int k = 0; k < 3; ++k) {
    pts[k].stress = s[k];
    pts[k].eta = 50 * (1 + 0.01 * k);
    pts[k].eta_err = 1;
    pts[k].flowing = true;
  }
  EXPECT_EQ(classify_flow_curve(pts, 0.1).cls, "newtonian");
  for (int k = 0; k < 3; ++k) pts[k].eta = 50 * std::pow(s[k], -0.3);
  EXPECT_EQ(classify_flow_curve(pts, 0.1).cls, "thinning");
  // Flowing at low σ̃, jammed above: γ̇ drops to 0, DST.
  pts[2].flowing = false;
  pts[2].jammed = true;
  const FlowClass j = classify_flow_curve(pts, 0.1);
  EXPECT_EQ(j.cls, "DST");
  EXPECT_EQ(j.jam_stress, 100);
  for (auto& p : pts) {
    p.flowing = false;
    p.jammed = true;
  }
  EXPECT_EQ(classify_flow_curve(pts, 0.1).cls, "jammed");
  // One flowing stress and nothing jammed above it cannot be classified.
  std::vector<FlowCurvePoint> one(1, pts[0]);
  one[0].flowing = true;
  one[0].jammed = false;
  EXPECT_EQ(classify_flow_curve(one, 0.1).cls, "undetermined");
}

// ---------------------------------------------------------------------------------------
// Interpolation and averages

TEST(Interpolation, ExactOnLinearDataAndNoExtrapolation) {
  const std::vector<double> x = {-0.12, -0.02, -0.08, -0.05};  // unsorted on purpose
  std::vector<double> y, e;
  for (double v : x) {
    y.push_back(3 - 7 * v);
    e.push_back(0.1);
  }
  for (double q : aligned_grid(-0.12, -0.02, 0.01)) {
    const Measured m = interpolate_linear(x, y, e, q);
    EXPECT_NEAR(m.value, 3 - 7 * q, 1e-12) << q;
    EXPECT_LE(m.err, 0.1 + 1e-15);
    EXPECT_GE(m.err, 0.1 / std::sqrt(2.0) - 1e-12);
  }
  EXPECT_TRUE(std::isnan(interpolate_linear(x, y, e, -0.13).value));
  EXPECT_TRUE(std::isnan(interpolate_linear(x, y, e, -0.01).value));
  EXPECT_EQ(interpolate_linear(x, y, e, -0.05).err, 0.1);
  EXPECT_EQ(aligned_grid(-0.125, -0.021, 0.01).size(), 10u);  // -0.12 .. -0.03
}

TEST(SeedAverage, MeanAndTheLargerOfScatterAndPropagatedError) {
  const SeedAverage a = seed_average({{1, 0.01}, {3, 0.01}, {kNaN, 1}});
  EXPECT_EQ(a.n, 2);
  EXPECT_DOUBLE_EQ(a.mean, 2);
  EXPECT_DOUBLE_EQ(a.std, std::sqrt(2.0));
  EXPECT_DOUBLE_EQ(a.err, 1.0);  // s/√2 = 1 > √(2·0.01²)/2
  const SeedAverage b = seed_average({{1, 0.5}, {1.1, 0.5}});
  EXPECT_DOUBLE_EQ(b.err, std::sqrt(0.5) / 2);  // √(0.5² + 0.5²)/2 > s/√2 = 0.05
  const SeedAverage c = seed_average({{4, 0.2}});
  EXPECT_EQ(c.err, 0.2);
  EXPECT_TRUE(std::isnan(c.std));
  EXPECT_NEAR(pooled_std({1, 3}, {1, 1}), std::sqrt(2.0), 1e-15);
}

TEST(SurfaceLabel, NamesTheFrictionWithoutCommas) {
  EXPECT_EQ(surface_label(1, "none", 0.3, "none", "min", 1), "mu_r=0.3");
  EXPECT_EQ(surface_label(1, "none", 0, "sin4", "min", 1), "textured");
  EXPECT_EQ(surface_label(0.5, "none", 0, "sin4", "min", 1), "mu_s=0.5 textured");
  EXPECT_EQ(surface_label(1, "none", 0, "sin4", "geometric", 1), "mu_r=sin4 peak=1 rule=geometric");
  EXPECT_EQ(surface_label(0.5, "none", 0.3, "none", "min", 1), "mu_s=0.5 mu_r=0.3");
  EXPECT_EQ(surface_label(1, "sin4", 0, "sin4", "min", 2), "mu_s=sin4 mu_r=sin4 peak=2 rule=min");
}

// ---------------------------------------------------------------------------------------
// The whole sweep

TEST(Sweep, GroupsAveragesFitsClassifiesAndMatches) {
  // Two surfaces; at σ̃ = 1 φ_m = 0.80, at σ̃ = 100 φ_m = 0.76 for "a"; two seeds each.
  std::vector<SweepRun> runs;
  const std::vector<double> phis = {0.60, 0.64, 0.68, 0.72};
  for (const char* surface : {"a", "b"})
    for (double stress : {1.0, 100.0}) {
      const double pm = stress == 1 ? 0.80 : (surface[0] == 'a' ? 0.76 : 0.78);
      for (double phi : phis)
        for (double seed : {1.0, 2.0}) {
          const double eta = maron_pierce(phi, pm, 2, 1) * (seed == 1 ? 1.01 : 1 / 1.01);
          runs.push_back(make_run(surface, stress, phi, seed, eta, 0.02 * eta));
        }
      runs.push_back(make_run(surface, stress, 0.80, 1, kNaN, kNaN, true));  // jammed
    }
  SweepOptions o;
  o.fit.bootstrap = 0;
  const SweepResults r = analyse_sweep(runs, o);
  ASSERT_EQ(r.surfaces.size(), 2u);
  ASSERT_EQ(r.points.size(), 2u * 2 * 5);
  ASSERT_EQ(r.fits.size(), 4u);
  for (const SweepFit& f : r.fits) {
    ASSERT_TRUE(f.fit.ok) << f.surface << " " << f.stress << ": " << f.fit.message;
    EXPECT_EQ(f.fit.n, 4);  // the jammed φ = 0.80 is left out
    const double pm = f.stress == 1 ? 0.80 : (f.surface == "a" ? 0.76 : 0.78);
    EXPECT_NEAR(f.fit.phi_m, pm, 2e-3) << f.surface << " " << f.stress;
  }
  for (const SweepPoint& p : r.points) {
    EXPECT_EQ(p.in_fit, p.phi < 0.79);
    EXPECT_EQ(p.state, p.phi < 0.79 ? "flowing" : "jammed");
    if (p.in_fit) {
      EXPECT_EQ(p.q.at("eta_r").n, 2);
      EXPECT_NEAR(p.dphi, p.phi - (p.stress == 1 ? 0.80 : (p.surface == "a" ? 0.76 : 0.78)), 3e-3);
    }
  }
  // η_r rises with σ̃ at every φ (φ_m falls), by less than σ̃ itself: continuous thickening
  // where the slope of ln η_r reaches 0.1, Newtonian below.
  int cst = 0;
  for (const SweepCurve& c : r.curves) {
    if (c.phi > 0.79) {
      EXPECT_EQ(c.cls.cls, "jammed");
      continue;
    }
    const double pm = c.surface == "a" ? 0.76 : 0.78;
    const double slope = std::log(maron_pierce(c.phi, pm, 2, 1) / maron_pierce(c.phi, 0.8, 2, 1)) / std::log(100.0);
    EXPECT_NEAR(c.cls.max_slope, slope, 0.02) << c.surface << " " << c.phi;
    EXPECT_EQ(c.cls.cls, slope >= 0.1 ? "CST" : "newtonian") << c.phi << " " << c.cls.reason;
    cst += c.cls.cls == "CST";
  }
  EXPECT_GE(cst, 3);
  // Matched Δφ: z_net is linear in φ, hence exact at every grid point.
  ASSERT_FALSE(r.matched.empty());
  for (const MatchedRow& m : r.matched) {
    EXPECT_NEAR(m.q.at("z_net").value, 2 + 10 * m.phi, 1e-10);
    EXPECT_NEAR(std::remainder(m.dphi, 0.01), 0, 1e-12);
  }
}
