// Hertzian contacts with sliding and rolling friction springs and Coulomb caps (model.md §4).
// Pure functions of the pair geometry, relative motion and the stored spring state.
#pragma once
#include "thicken/types.hpp"

namespace thicken {

struct ContactParams {
  double h_r = 0.005;   // roughness length: contact when h < h_r
  double h_min = 1e-5;  // gap floor
  double kn = 1e5;      // Hertz stiffness, F^n = k_n δ^{3/2}
};

// Spring state of one contact, kept from formation to opening.
struct ContactSprings {
  Vec2 xi_t = Vec2::Zero();  // sliding spring ξ^t (tangent)
  Vec2 xi_r = Vec2::Zero();  // rolling spring ξ^r (tangent)
};

bool in_contact(double h, const ContactParams& p);
// δ_n = h_r − max(h, h_min)
double normal_overlap(double h, const ContactParams& p);
// Hertz force on i from j: −k_n δ^{3/2} n.
Vec2 hertz_force(double delta, const Vec2& n, const ContactParams& p);
// k_t = (2/7) |F^n| / δ_n
double tangential_stiffness(double fn_magnitude, double delta);

// dξ^t/dt = (U_i − U_j)_⊥ + (a_i Ω_i + a_j Ω_j) ẑ × n ; dU = U_i − U_j (the image velocity of j).
Vec2 sliding_spring_rate(const Vec2& dU, double a_i, double omega_i, double a_j, double omega_j,
                         const Vec2& n);
// dξ^r/dt = ã (Ω_i − Ω_j) ẑ × n, ã = a_i a_j/(a_i + a_j).
Vec2 rolling_spring_rate(double a_i, double omega_i, double a_j, double omega_j, const Vec2& n);

// Projects ξ onto the tangent of the current normal n, keeping its length (zero stays zero).
Vec2 keep_tangent(const Vec2& xi, const Vec2& n);

// Spring force −k_t ξ capped at `cap` in magnitude. When capped, ξ is shortened so that
// k_t |ξ| = cap, and *capped is set.
Vec2 coulomb_spring_force(Vec2& xi, double kt, double cap, bool* capped);

// Everything a contact exerts, for given springs (modified in place by the cap and tangency).
struct ContactForce {
  double delta = 0;           // δ_n
  Vec2 Fn = Vec2::Zero();     // normal force on i (on j: −Fn)
  Vec2 Ft = Vec2::Zero();     // sliding force on i (on j: −Ft)
  Vec2 Fr = Vec2::Zero();     // rolling quasi-force (no net force)
  double torque_i = 0;        // T^s_ij + T^r_ij on i (z)
  double torque_j = 0;        // T^s_ji + T^r_ji on j (z)
  bool sliding_capped = false;
  bool rolling_capped = false;
};

ContactForce contact_force(double h, const Vec2& n, double a_i, double a_j, double mu_s,
                           double mu_r, ContactSprings& springs, const ContactParams& p);

// One contact of a configuration as evaluate_forces records it (interactions.hpp), and as the
// decomposition gathers it for output (spatial_domain.hpp).
struct ContactRecord {
  int pair;                   // index in the pair list
  double delta;               // δ_n
  double fn;                  // |F^n|
  Vec2 Ft, Fr, xi_t, xi_r;    // sliding force on i, rolling quasi-force, springs
  double torque_i, torque_j;  // sliding + rolling torques on i and j
  double mu_s, mu_r;          // coefficients at this contact
  bool sliding_capped, rolling_capped;
};

}  // namespace thicken
