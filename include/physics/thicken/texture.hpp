// Surface-textured friction coefficients (model.md §5): μ as a function of the contact's
// angular position in each particle's body frame, and the rule that combines two surfaces.
#pragma once
#include "thicken/types.hpp"
#include <string>

namespace thicken {

enum class Texture { none, sin4 };
enum class FrictionRule { min, geometric, arithmetic };

// Parses "none" | "sin4" and "min" | "geometric" | "arithmetic"; throws std::invalid_argument
// naming the allowed values otherwise.
Texture parse_texture(const std::string& s);
FrictionRule parse_friction_rule(const std::string& s);
const char* to_string(Texture t);
const char* to_string(FrictionRule r);

// Local coefficient of one surface at body-frame angle θ.
// none: mu (uniform);  sin4: mu_peak · ½[sin 4θ + 1]  (mu_peak = 1 gives model.md's default).
double surface_mu(Texture t, double mu, double mu_peak, double theta);

// Body-frame contact angles: θ_i = atan2(n) − ψ_i on i, θ_j = atan2(−n) − ψ_j on j.
double contact_angle_i(const Vec2& n, double psi_i);
double contact_angle_j(const Vec2& n, double psi_j);

double combine_friction(double mu_i, double mu_j, FrictionRule rule);

// Random-pairing predictions for the sin4 texture (μ_peak = 1): the PDF of one surface,
// P(m) = 1/(π√(m(1−m))), its CDF F(m) = (2/π) arcsin √m, and the contact PDF and mean
// under the min rule: 2[1 − F(m)] P(m), mean 1/2 − 2/π².
double texture_pdf(double m);
double texture_cdf(double m);
double min_rule_contact_pdf(double m);
double random_pairing_mean(FrictionRule rule);  // min: 1/2 − 2/π², geometric: 4/π², arithmetic: 1/2

}  // namespace thicken
