// Surface-textured friction (model.md §5).
#include "thicken/texture.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

using namespace thicken;

namespace {
Vec2 unit(double angle) { return Vec2(std::cos(angle), std::sin(angle)); }
// Difference of two angles wrapped to (−π, π].
double angle_diff(double a, double b) { return std::remainder(a - b, 2 * kPi); }
double mu4(double theta) { return surface_mu(Texture::sin4, 0.0, 1.0, theta); }

// ∫_a^b f(m) dm for densities with 1/√ singularities at 0 and 1: with m = sin²u,
// dm = sin 2u du, and the integrand becomes smooth; midpoint rule in u.
template <class F>
double integrate_m(F f, double a, double b, int n = 4000) {
  const double ua = std::asin(std::sqrt(a)), ub = std::asin(std::sqrt(b));
  const double du = (ub - ua) / n;
  double s = 0;
  for (int k = 0; k < n; ++k) {
    const double uu = ua + (k + 0.5) * du, m = std::sin(uu) * std::sin(uu);
    s += f(m) * std::sin(2 * uu) * du;
  }
  return s;
}
}  // namespace

// ---------------------------------------------------------------- the texture

TEST(Texture, UniformSurface) {
  for (double th : {-3.0, 0.0, 0.4, 2.0}) {
    EXPECT_EQ(surface_mu(Texture::none, 0.3, 1.0, th), 0.3);
    EXPECT_EQ(surface_mu(Texture::none, 0.5, 0.7, th), 0.5);
  }
}

TEST(Texture, Sin4Values) {
  EXPECT_NEAR(mu4(kPi / 8), 1.0, 1e-15);       // peak
  EXPECT_NEAR(mu4(-kPi / 8), 0.0, 1e-15);      // trough
  EXPECT_NEAR(mu4(3 * kPi / 8), 0.0, 1e-15);
  EXPECT_NEAR(mu4(0.0), 0.5, 1e-15);
  EXPECT_NEAR(mu4(kPi / 4), 0.5, 1e-15);
  EXPECT_NEAR(mu4(0.1), 0.5 * (std::sin(0.4) + 1), 1e-15);
  // mu_peak scales the whole profile.
  EXPECT_NEAR(surface_mu(Texture::sin4, 0.0, 0.6, kPi / 8), 0.6, 1e-15);
  EXPECT_NEAR(surface_mu(Texture::sin4, 0.0, 0.6, 0.1), 0.3 * (std::sin(0.4) + 1), 1e-15);
}

TEST(Texture, ContactAngles) {
  for (double a : {0.0, 0.3, 1.7, -2.5, 3.0})
    for (double psi : {0.0, 0.25, -1.0, 7.0}) {
      const Vec2 n = unit(a);
      EXPECT_NEAR(angle_diff(contact_angle_i(n, psi), a - psi), 0.0, 1e-13);
      // j sees the contact at the opposite direction −n.
      EXPECT_NEAR(angle_diff(contact_angle_j(n, psi), a + kPi - psi), 0.0, 1e-13);
    }
  EXPECT_NEAR(contact_angle_i(Vec2(0, 1), 0.0), kPi / 2, 1e-15);
  EXPECT_NEAR(contact_angle_j(Vec2(0, 1), 0.0), -kPi / 2, 1e-15);
  EXPECT_NEAR(contact_angle_i(Vec2(0, 1), 0.5), kPi / 2 - 0.5, 1e-15);
  EXPECT_NEAR(contact_angle_j(Vec2(0, 1), 0.5), -kPi / 2 - 0.5, 1e-15);
}

TEST(Texture, BodyFrame) {
  // Peak of i's texture at body angle π/8.
  EXPECT_NEAR(mu4(contact_angle_i(unit(kPi / 8), 0.0)), 1.0, 1e-14);
  // Turning the particle by π/8 moves the peak with it: same n now sees θ = 0 ...
  EXPECT_NEAR(mu4(contact_angle_i(unit(kPi / 8), kPi / 8)), 0.5, 1e-14);
  // ... and the peak is found at n = π/4.
  EXPECT_NEAR(mu4(contact_angle_i(unit(kPi / 4), kPi / 8)), 1.0, 1e-14);
  // For j the contact is at −n: n = −unit(π/8) is j's peak.
  EXPECT_NEAR(mu4(contact_angle_j(-unit(kPi / 8), 0.0)), 1.0, 1e-14);
  EXPECT_NEAR(mu4(contact_angle_j(-unit(kPi / 4), kPi / 8)), 1.0, 1e-14);
  // Sign of ψ: turning by +π/8 puts the trough where the mid-value was.
  EXPECT_NEAR(mu4(contact_angle_i(unit(0.0), kPi / 8)), 0.0, 1e-14);

  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-kPi, kPi);
  for (int k = 0; k < 200; ++k) {
    const double a = u(rng), psi = u(rng), rot = u(rng);
    const Vec2 n = unit(a);
    // sin 4θ has period π/2: a quarter turn of the particle changes nothing.
    EXPECT_NEAR(mu4(contact_angle_i(n, psi + kPi / 2)), mu4(contact_angle_i(n, psi)), 1e-12);
    EXPECT_NEAR(mu4(contact_angle_j(n, psi + kPi / 2)), mu4(contact_angle_j(n, psi)), 1e-12);
    // Rotating particle and contact together leaves the local value unchanged.
    EXPECT_NEAR(mu4(contact_angle_i(unit(a + rot), psi + rot)), mu4(contact_angle_i(n, psi)),
                1e-12);
    EXPECT_NEAR(mu4(contact_angle_j(unit(a + rot), psi + rot)), mu4(contact_angle_j(n, psi)),
                1e-12);
  }
}

// ---------------------------------------------------------------- rules and parsing

TEST(Texture, CombinationRules) {
  EXPECT_NEAR(combine_friction(0.2, 0.8, FrictionRule::min), 0.2, 1e-15);
  EXPECT_NEAR(combine_friction(0.8, 0.2, FrictionRule::min), 0.2, 1e-15);
  EXPECT_NEAR(combine_friction(0.2, 0.8, FrictionRule::geometric), 0.4, 1e-15);
  EXPECT_NEAR(combine_friction(0.8, 0.2, FrictionRule::geometric), 0.4, 1e-15);
  EXPECT_NEAR(combine_friction(0.2, 0.8, FrictionRule::arithmetic), 0.5, 1e-15);
  EXPECT_NEAR(combine_friction(0.8, 0.2, FrictionRule::arithmetic), 0.5, 1e-15);
  EXPECT_NEAR(combine_friction(0.0, 0.9, FrictionRule::geometric), 0.0, 1e-15);
  for (auto r : {FrictionRule::min, FrictionRule::geometric, FrictionRule::arithmetic})
    EXPECT_NEAR(combine_friction(0.3, 0.3, r), 0.3, 1e-15);
}

TEST(Texture, Parsing) {
  EXPECT_EQ(parse_texture("none"), Texture::none);
  EXPECT_EQ(parse_texture("sin4"), Texture::sin4);
  EXPECT_EQ(parse_friction_rule("min"), FrictionRule::min);
  EXPECT_EQ(parse_friction_rule("geometric"), FrictionRule::geometric);
  EXPECT_EQ(parse_friction_rule("arithmetic"), FrictionRule::arithmetic);
  for (auto t : {Texture::none, Texture::sin4}) EXPECT_EQ(parse_texture(to_string(t)), t);
  for (auto r : {FrictionRule::min, FrictionRule::geometric, FrictionRule::arithmetic})
    EXPECT_EQ(parse_friction_rule(to_string(r)), r);

  try {
    parse_texture("sin3");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("sin3"), std::string::npos);
    EXPECT_NE(m.find("none"), std::string::npos);
    EXPECT_NE(m.find("sin4"), std::string::npos);
  }
  try {
    parse_friction_rule("max");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    for (const char* w : {"max", "min", "geometric", "arithmetic"})
      EXPECT_NE(m.find(w), std::string::npos) << w;
  }
  EXPECT_THROW(parse_texture(""), std::invalid_argument);
  EXPECT_THROW(parse_friction_rule("Min"), std::invalid_argument);
}

// ---------------------------------------------------------------- random-pairing analytics

TEST(Texture, SurfaceDistribution) {
  EXPECT_NEAR(integrate_m(texture_pdf, 0.0, 1.0), 1.0, 1e-10);
  EXPECT_NEAR(texture_cdf(0.5), 0.5, 1e-15);
  EXPECT_EQ(texture_cdf(0.0), 0.0);
  EXPECT_EQ(texture_cdf(1.0), 1.0);
  EXPECT_EQ(texture_pdf(-0.1), 0.0);
  EXPECT_EQ(texture_pdf(1.1), 0.0);
  EXPECT_NEAR(texture_pdf(0.5), 2.0 / kPi, 1e-15);
  for (double m : {0.05, 0.2, 0.5, 0.7, 0.95}) {
    const double d = 1e-6;
    EXPECT_NEAR((texture_cdf(m + d) - texture_cdf(m - d)) / (2 * d), texture_pdf(m),
                1e-7 * texture_pdf(m));
    EXPECT_NEAR(integrate_m(texture_pdf, 0.0, m), texture_cdf(m), 1e-10);
  }
  // The surface average of the texture is 0.5.
  EXPECT_NEAR(integrate_m([](double m) { return m * texture_pdf(m); }, 0.0, 1.0), 0.5, 1e-10);
}

TEST(Texture, MinRuleContactDistribution) {
  EXPECT_NEAR(integrate_m(min_rule_contact_pdf, 0.0, 1.0), 1.0, 1e-10);
  // It is the density of min(m1, m2): CDF 1 − (1 − F)².
  for (double m : {0.1, 0.3, 0.5, 0.8}) {
    const double F = texture_cdf(m);
    EXPECT_NEAR(integrate_m(min_rule_contact_pdf, 0.0, m), 1 - (1 - F) * (1 - F), 1e-10);
  }
  const double mean_min =
      integrate_m([](double m) { return m * min_rule_contact_pdf(m); }, 0.0, 1.0);
  EXPECT_NEAR(mean_min, random_pairing_mean(FrictionRule::min), 1e-7);  // quadrature error
  EXPECT_NEAR(random_pairing_mean(FrictionRule::min), 0.5 - 2 / (kPi * kPi), 1e-15);
  EXPECT_NEAR(random_pairing_mean(FrictionRule::min), 0.2974, 1e-4);
  // Geometric: (E√m)² for independent surfaces.
  const double e_sqrt = integrate_m([](double m) { return std::sqrt(m) * texture_pdf(m); }, 0, 1);
  EXPECT_NEAR(random_pairing_mean(FrictionRule::geometric), e_sqrt * e_sqrt, 1e-7);
  EXPECT_NEAR(random_pairing_mean(FrictionRule::geometric), 0.405, 1e-3);
  EXPECT_EQ(random_pairing_mean(FrictionRule::arithmetic), 0.5);
}

TEST(Texture, RandomPairingMonteCarlo) {
  // Random contact directions and orientations of both particles, through the same calls the
  // simulator makes: contact angle, local coefficient, combination rule.
  const int N = 400000;
  std::mt19937_64 rng(20240611);
  std::uniform_real_distribution<double> ang(0.0, 2 * kPi);
  const FrictionRule rules[3] = {FrictionRule::min, FrictionRule::geometric,
                                 FrictionRule::arithmetic};
  double sum[3] = {0, 0, 0}, sum2[3] = {0, 0, 0};
  const int nb = 10;
  std::vector<double> hist(nb, 0.0);
  for (int k = 0; k < N; ++k) {
    const Vec2 n = unit(ang(rng));
    const double psi_i = ang(rng), psi_j = ang(rng);
    const double mi = surface_mu(Texture::sin4, 0.0, 1.0, contact_angle_i(n, psi_i));
    const double mj = surface_mu(Texture::sin4, 0.0, 1.0, contact_angle_j(n, psi_j));
    for (int r = 0; r < 3; ++r) {
      const double m = combine_friction(mi, mj, rules[r]);
      sum[r] += m;
      sum2[r] += m * m;
    }
    const double mmin = combine_friction(mi, mj, FrictionRule::min);
    hist[std::min(nb - 1, static_cast<int>(mmin * nb))] += 1;
  }
  for (int r = 0; r < 3; ++r) {
    const double mean = sum[r] / N, var = sum2[r] / N - mean * mean;
    const double se = std::sqrt(var / N);
    EXPECT_NEAR(mean, random_pairing_mean(rules[r]), 4 * se) << to_string(rules[r]);
    EXPECT_LT(se, 1e-3);
  }
  // Histogram of the min rule against the predicted contact PDF.
  double chi2 = 0;
  for (int b = 0; b < nb; ++b) {
    const double expect = N * integrate_m(min_rule_contact_pdf, double(b) / nb, double(b + 1) / nb);
    EXPECT_NEAR(hist[b], expect, 4.5 * std::sqrt(expect)) << "bin " << b;
    chi2 += (hist[b] - expect) * (hist[b] - expect) / expect;
  }
  EXPECT_LT(chi2, 27.9);  // χ² with 9 degrees of freedom, p = 0.001
}
