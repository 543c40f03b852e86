// Surface-textured friction coefficients and combination rules (model.md §5).
#include "thicken/texture.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace thicken {

Texture parse_texture(const std::string& s) {
  if (s == "none") return Texture::none;
  if (s == "sin4") return Texture::sin4;
  throw std::invalid_argument("unknown texture '" + s + "' (allowed: none, sin4)");
}

FrictionRule parse_friction_rule(const std::string& s) {
  if (s == "min") return FrictionRule::min;
  if (s == "geometric") return FrictionRule::geometric;
  if (s == "arithmetic") return FrictionRule::arithmetic;
  throw std::invalid_argument("unknown friction rule '" + s +
                              "' (allowed: min, geometric, arithmetic)");
}

const char* to_string(Texture t) {
  switch (t) {
    case Texture::none: return "none";
    case Texture::sin4: return "sin4";
  }
  return "?";
}

const char* to_string(FrictionRule r) {
  switch (r) {
    case FrictionRule::min: return "min";
    case FrictionRule::geometric: return "geometric";
    case FrictionRule::arithmetic: return "arithmetic";
  }
  return "?";
}

double surface_mu(Texture t, double mu, double mu_peak, double theta) {
  switch (t) {
    case Texture::none: return mu;
    case Texture::sin4: return mu_peak * 0.5 * (std::sin(4.0 * theta) + 1.0);
  }
  return mu;
}

// Body-frame angles (model.md §5); not wrapped, only sin/cos of them are used.
double contact_angle_i(const Vec2& n, double psi_i) { return std::atan2(n.y(), n.x()) - psi_i; }
double contact_angle_j(const Vec2& n, double psi_j) { return std::atan2(-n.y(), -n.x()) - psi_j; }

double combine_friction(double mu_i, double mu_j, FrictionRule rule) {
  switch (rule) {
    case FrictionRule::min: return std::min(mu_i, mu_j);
    case FrictionRule::geometric: return std::sqrt(mu_i * mu_j);
    case FrictionRule::arithmetic: return 0.5 * (mu_i + mu_j);
  }
  return std::min(mu_i, mu_j);
}

// m = ½(sin φ + 1) with φ uniform (model.md §5). Densities are zero outside the open (0, 1).
double texture_pdf(double m) {
  if (m <= 0 || m >= 1) return 0.0;
  return 1.0 / (kPi * std::sqrt(m * (1.0 - m)));
}

double texture_cdf(double m) {
  if (m <= 0) return 0.0;
  if (m >= 1) return 1.0;
  return (2.0 / kPi) * std::asin(std::sqrt(m));
}

double min_rule_contact_pdf(double m) { return 2.0 * (1.0 - texture_cdf(m)) * texture_pdf(m); }

double random_pairing_mean(FrictionRule rule) {
  switch (rule) {
    case FrictionRule::min: return 0.5 - 2.0 / (kPi * kPi);
    case FrictionRule::geometric: return 4.0 / (kPi * kPi);
    case FrictionRule::arithmetic: return 0.5;
  }
  return 0.5;
}

}  // namespace thicken
