// Hertz contact, sliding and rolling friction springs with Coulomb caps (model.md §4).
// Conventions (model.md §1): n points from i to j, t = ẑ × n = perp(n), forces are on i from j.
#include "thicken/contact.hpp"

#include <algorithm>
#include <cmath>

namespace thicken {

bool in_contact(double h, const ContactParams& p) { return h < p.h_r; }

double normal_overlap(double h, const ContactParams& p) { return p.h_r - std::max(h, p.h_min); }

Vec2 hertz_force(double delta, const Vec2& n, const ContactParams& p) {
  if (delta <= 0) return Vec2::Zero();
  return -p.kn * delta * std::sqrt(delta) * n;  // −k_n δ^{3/2} n: pushes i away from j
}

double tangential_stiffness(double fn_magnitude, double delta) {
  if (delta <= 0) return 0.0;
  return (2.0 / 7.0) * fn_magnitude / delta;
}

Vec2 sliding_spring_rate(const Vec2& dU, double a_i, double omega_i, double a_j, double omega_j,
                         const Vec2& n) {
  // Slip of i's surface relative to j's at the contact point: the surface of i moves with
  // U_i + Ω_i ẑ×(a_i n), that of j with U_j + Ω_j ẑ×(−a_j n).
  const Vec2 dU_perp = dU - dU.dot(n) * n;
  return dU_perp + (a_i * omega_i + a_j * omega_j) * perp(n);
}

Vec2 rolling_spring_rate(double a_i, double omega_i, double a_j, double omega_j, const Vec2& n) {
  const double a_red = a_i * a_j / (a_i + a_j);
  return a_red * (omega_i - omega_j) * perp(n);
}

Vec2 keep_tangent(const Vec2& xi, const Vec2& n) {
  const double len = xi.norm();
  if (len == 0) return Vec2::Zero();
  const Vec2 t = perp(n);
  const double s = xi.dot(t);
  if (s == 0) return Vec2::Zero();  // ξ along n: no tangent direction to keep
  return (s > 0 ? len : -len) * t;
}

Vec2 coulomb_spring_force(Vec2& xi, double kt, double cap, bool* capped) {
  Vec2 f = -kt * xi;
  const double fmag = f.norm();
  const bool over = fmag > cap;
  if (over) {
    // Coulomb: |F| = cap along −ξ; stored ξ shortened so that k_t |ξ| = cap (model.md §4).
    const double scale = cap / fmag;
    f *= scale;
    xi *= scale;
  }
  if (capped) *capped = over;
  return f;
}

ContactForce contact_force(double h, const Vec2& n, double a_i, double a_j, double mu_s,
                           double mu_r, ContactSprings& springs, const ContactParams& p) {
  ContactForce c;
  if (!in_contact(h, p)) return c;  // open: no force; the caller resets the springs
  c.delta = normal_overlap(h, p);
  c.Fn = hertz_force(c.delta, n, p);
  const double fn = p.kn * c.delta * std::sqrt(c.delta);
  const double kt = tangential_stiffness(fn, c.delta);

  springs.xi_t = keep_tangent(springs.xi_t, n);
  springs.xi_r = keep_tangent(springs.xi_r, n);
  c.Ft = coulomb_spring_force(springs.xi_t, kt, mu_s * fn, &c.sliding_capped);
  c.Fr = coulomb_spring_force(springs.xi_r, kt, mu_r * fn, &c.rolling_capped);

  // T^s: a_i n×F^t on i, a_j n×F^t on j; T^r: ã n×F^r on i, −ã n×F^r on j (model.md §4).
  const double a_red = a_i * a_j / (a_i + a_j);
  const double ts = cross(n, c.Ft);
  const double tr = a_red * cross(n, c.Fr);
  c.torque_i = a_i * ts + tr;
  c.torque_j = a_j * ts - tr;
  return c;
}

}  // namespace thicken
