#include "thicken/interactions.hpp"
#include "thicken/domain.hpp"
#include "thicken/drag.hpp"
#include "thicken/lubrication.hpp"
#include <cmath>

namespace thicken {

namespace {

Vec2 velocity(const std::vector<double>& V, int i) { return Vec2(V[3 * i], V[3 * i + 1]); }

// U_i − U_j' for the image of j used by the pair: Ũ_i − Ũ_j + γ̇ (y_i − y_j') x̂.
Vec2 relative_velocity(const std::vector<double>& V, int i, int j, const PairGeometry& g,
                       double rate) {
  return velocity(V, i) - velocity(V, j) - Vec2(rate * g.d.y(), 0);
}

// Calls visit(k, pair, functions, normal) for every pair of the list within the lubrication
// range, with its lubrication functions.
template <class Visit>
void for_each_lubricated_pair(const Particles& p, const PairList& list, const ForceField& f,
                              const Params& prm, Visit visit) {
  const LubricationParams lp = prm.lubrication();
  const auto& pairs = list.pairs();
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const PairGeometry& g = f.geometry[k];
    if (g.h > prm.h_cut) continue;
    const Pair& q = pairs[k];
    visit(static_cast<int>(k), q, lubrication_functions(p.radius[q.i], p.radius[q.j], g.h, lp), g.n);
  }
}

// Adds a pair's stresslet to S, if this rank counts the pair.
void add_stresslet(const Particles& p, const Pair& q, const LubricationFunctions& fn, const Vec2& n,
                   StressletOperator& S) {
  if (!counted_here(p, q)) return;
  S.pairs.push_back({q.i, q.j, pair_stresslet_coefficients(fn, n)});
  S.strain += pair_stresslet_strain(fn, n);
}

void add_isolated_stresslets(const Particles& p, StressletOperator& S) {
  for (int i = 0; i < p.owned(); ++i) S.strain.y() += isolated_stresslet_xy(p.radius[i]);
}

}  // namespace

void contact_friction(const Params& prm, const Particles& p, int i, int j, const Vec2& n,
                      double* mu_s, double* mu_r) {
  *mu_s = prm.mu_s;
  *mu_r = prm.mu_r;
  // Plain surfaces (most runs): no contact angles (two atan2 per contact, 2 % of a step at N = 10³).
  if (prm.mu_s_texture == Texture::none && prm.mu_r_texture == Texture::none) return;
  const double ti = contact_angle_i(n, p.psi[i]), tj = contact_angle_j(n, p.psi[j]);
  auto coefficient = [&](Texture t, double mu) {
    if (t == Texture::none) return mu;
    return combine_friction(surface_mu(t, mu, prm.texture_peak, ti),
                            surface_mu(t, mu, prm.texture_peak, tj), prm.friction_rule);
  };
  *mu_s = coefficient(prm.mu_s_texture, prm.mu_s);
  *mu_r = coefficient(prm.mu_r_texture, prm.mu_r);
}

void evaluate_forces(const Box& box, const Particles& p, PairList& list, const Params& prm,
                     ForceField& out) {
  const int n = p.size();
  auto& pairs = list.pairs();
  out.geometry.resize(pairs.size());
  out.FP.assign(3 * n, 0.0);
  out.contact_moment.setZero();
  out.repulsion_moment.setZero();
  out.contacts.clear();
  const ContactParams cp = prm.contact();
  const RepulsionParams rp = prm.repulsion();

  for (std::size_t k = 0; k < pairs.size(); ++k) {
    Pair& q = pairs[k];
    const PairGeometry& g = out.geometry[k] = pair_geometry(box, p, q.i, q.j);
    auto add = [&](const Vec2& F_on_i, double T_i, double T_j) {
      out.FP[3 * q.i] += F_on_i.x();
      out.FP[3 * q.i + 1] += F_on_i.y();
      out.FP[3 * q.i + 2] += T_i;
      out.FP[3 * q.j] -= F_on_i.x();
      out.FP[3 * q.j + 1] -= F_on_i.y();
      out.FP[3 * q.j + 2] += T_j;
    };
    const bool counted = counted_here(p, q);  // force moments: each pair once over the ranks
    if (g.h <= prm.h_cut) {
      const Vec2 Frep = repulsion_force(g.h, g.n, rp);
      add(Frep, 0, 0);
      if (counted) out.repulsion_moment += force_moment(Frep, g.d);
    }
    if (!in_contact(g.h, cp)) {  // opening resets the springs (model.md §4)
      q.contact = false;
      q.springs = ContactSprings{};
      continue;
    }
    q.contact = true;
    ContactRecord c;
    contact_friction(prm, p, q.i, q.j, g.n, &c.mu_s, &c.mu_r);
    const ContactForce cf =
        contact_force(g.h, g.n, p.radius[q.i], p.radius[q.j], c.mu_s, c.mu_r, q.springs, cp);
    add(cf.Fn + cf.Ft, cf.torque_i, cf.torque_j);
    if (counted) out.contact_moment += force_moment(cf.Fn + cf.Ft, g.d);
    c.pair = static_cast<int>(k);
    c.delta = cf.delta;
    c.fn = cf.Fn.norm();
    c.Ft = cf.Ft;
    c.Fr = cf.Fr;
    c.xi_t = q.springs.xi_t;
    c.xi_r = q.springs.xi_r;
    c.torque_i = cf.torque_i;
    c.torque_j = cf.torque_j;
    c.sliding_capped = cf.sliding_capped;
    c.rolling_capped = cf.rolling_capped;
    out.contacts.push_back(c);
  }
}

namespace {

// Calls visit(contact, geometry, K, g, v_E, sliding) for each spring of an uncapped contact
// (a cap of 0, μ = 0, holds no spring): K = dt k_t; g maps the pair's (Ũ_i, W̃_i, Ũ_j, W̃_j) to
// the spring's rate along t = ẑ × n, v_E is that rate per unit γ̇ of the affine flow.
// Sliding: v = t·(U_i − U_j') + a_i Ω_i + a_j Ω_j (sliding_spring_rate), the force −K v t on i
// and +K v t on j, torques −a_i K v and −a_j K v. Rolling: v = ã (Ω_i − Ω_j), torques −ã K v
// and +ã K v (contact.cpp).
template <class Visit>
void for_each_implicit_spring(const Particles& p, const PairList& list, const ForceField& f, double spring_dt,
                              Visit visit) {
  if (!(spring_dt > 0)) return;
  for (const ContactRecord& c : f.contacts) {
    const Pair& q = list.pairs()[c.pair];
    const PairGeometry& geo = f.geometry[c.pair];
    const double ai = p.radius[q.i], aj = p.radius[q.j], K = spring_dt * tangential_stiffness(c.fn, c.delta);
    const Vec2 t = perp(geo.n);
    if (!c.sliding_capped && c.mu_s * c.fn > 0) {
      Vec6 g;
      g << t.x(), t.y(), ai, -t.x(), -t.y(), aj;
      // U∞_i − U∞_j' = −γ̇ d_y x̂ and Ω∞ = −γ̇/2.
      visit(c, geo, K, g, -geo.d.y() * t.x() - 0.5 * (ai + aj), true);
    }
    if (!c.rolling_capped && c.mu_r * c.fn > 0) {
      const double a_red = ai * aj / (ai + aj);
      Vec6 g;
      g << 0, 0, a_red, 0, 0, -a_red;
      visit(c, geo, K, g, 0.0, false);
    }
  }
}

double pair_product(const Vec6& g, const std::vector<double>& V, int i, int j) {
  double s = 0;
  for (int k = 0; k < 3; ++k) s += g[k] * V[3 * i + k] + g[3 + k] * V[3 * j + k];
  return s;
}

}  // namespace

void assemble_resistance(const Particles& p, const PairList& list, const ForceField& f,
                         const Params& prm, ResistanceSolver& solver, std::vector<double>& rhs_E,
                         StressletOperator& S, double spring_dt) {
  rhs_E.assign(3 * p.size(), 0.0);
  S.clear();
  S.pairs.reserve(list.pairs().size());  // at most one per pair: no regrowth within a pattern
  add_isolated_stresslets(p, S);
  for (int i = 0; i < p.owned(); ++i)
    solver.add_self(i, drag_translation(p.radius[i]), drag_rotation(p.radius[i]));
  // The springs' blocks by pair, added to the pair's lubrication block (every contact is in
  // the lubrication range).
  std::vector<int> springs_of(spring_dt > 0 ? list.pairs().size() : 0, -1);
  std::vector<std::pair<Mat6, Vec6>> springs;  // K g gᵀ and −K v_E g
  springs.reserve(spring_dt > 0 ? f.contacts.size() : 0);
  for_each_implicit_spring(p, list, f, spring_dt,
                           [&](const ContactRecord& c, const PairGeometry&, double K, const Vec6& g, double vE, bool) {
                             if (springs_of[c.pair] < 0) {
                               springs_of[c.pair] = static_cast<int>(springs.size());
                               springs.emplace_back(Mat6::Zero(), Vec6::Zero());
                             }
                             auto& [block, strain] = springs[springs_of[c.pair]];
                             // K (g_a g_b), not (K g_a) g_b: the block is then symmetric to the
                             // last bit, as the factor and a restart's saved matrix assume.
                             for (int a = 0; a < 6; ++a)
                               for (int b = 0; b < 6; ++b) block(a, b) += K * (g[a] * g[b]);
                             strain -= K * vE * g;
                           });
  for_each_lubricated_pair(p, list, f, prm, [&](int k, const Pair& q, const LubricationFunctions& fn, const Vec2& n) {
    PairResistance r = lubrication_pair(fn, n, LubricationBlocks::force);
    if (!springs_of.empty() && springs_of[k] >= 0) {
      r.R_FU += springs[springs_of[k]].first;
      for (int c = 0; c < 6; ++c) r.R_FE[c] += springs[springs_of[k]].second[c];
    }
    solver.add_pair(k, q.i, q.j, r.R_FU);
    for (int c = 0; c < 3; ++c) {
      rhs_E[3 * q.i + c] += r.R_FE[c];
      rhs_E[3 * q.j + c] += r.R_FE[3 + c];
    }
    add_stresslet(p, q, fn, n, S);
  });
}

ImplicitSpringSums implicit_spring_sums(const Particles& p, const PairList& list, const ForceField& f,
                                        double spring_dt, const std::vector<double>& V, double c) {
  ImplicitSpringSums sums;
  for_each_implicit_spring(p, list, f, spring_dt,
                           [&](const ContactRecord& rec, const PairGeometry& geo, double K, const Vec6& g, double vE,
                               bool sliding) {
                             const Pair& q = list.pairs()[rec.pair];
                             if (!sliding || !counted_here(p, q)) return;
                             const double v = pair_product(g, V, q.i, q.j) + c * vE;
                             const Vec2 dF = -K * v * perp(geo.n);  // on i
                             sums.moment += force_moment(dF, geo.d);
                             sums.strain_dissipation += K * vE * vE;
                             sums.lever += 0.5 * c * geo.h * cross(geo.n, dF);
                           });
  return sums;
}

StressletOperator stresslet_operator(const Particles& p, const PairList& list, const ForceField& f,
                                     const Params& prm) {
  StressletOperator S;
  add_isolated_stresslets(p, S);
  for_each_lubricated_pair(p, list, f, prm, [&](int, const Pair& q, const LubricationFunctions& fn,
                                                 const Vec2& n) { add_stresslet(p, q, fn, n, S); });
  return S;
}

Stress3 hydrodynamic_stresslet(const StressletOperator& S, const std::vector<double>& V, double c) {
  Stress3 sum = c * S.strain;
  for (const auto& b : S.pairs) sum -= stresslet_velocity_product(b.R_SU, &V[3 * b.i], &V[3 * b.j]);
  return sum;
}

Stress3 hydrodynamic_stresslet(const Particles& p, const PairList& list, const ForceField& f,
                               const Params& prm, const std::vector<double>& V, double c) {
  return hydrodynamic_stresslet(stresslet_operator(p, list, f, prm), V, c);
}

double interaction_power(const Particles& p, const PairList& list, const ForceField& f,
                         const Params& prm, const std::vector<double>& V, double rate) {
  // Forces act on the relative velocity U_i − U_j' of the image pair; torques on the
  // absolute angular velocities Ω = W̃ + Ω∞. Rolling quasi-forces act only through torques.
  const auto& pairs = list.pairs();
  const double omega_inf = affine_omega(rate);
  const RepulsionParams rp = prm.repulsion();
  double P = 0;
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const PairGeometry& g = f.geometry[k];
    if (g.h <= prm.h_cut && counted_here(p, pairs[k]))
      P += repulsion_force(g.h, g.n, rp).dot(relative_velocity(V, pairs[k].i, pairs[k].j, g, rate));
  }
  for (const ContactRecord& c : f.contacts) {
    const Pair& q = pairs[c.pair];
    if (!counted_here(p, q)) continue;
    const PairGeometry& g = f.geometry[c.pair];
    const Vec2 F = -c.fn * g.n + c.Ft;
    P += F.dot(relative_velocity(V, q.i, q.j, g, rate)) +
         c.torque_i * (V[3 * q.i + 2] + omega_inf) + c.torque_j * (V[3 * q.j + 2] + omega_inf);
  }
  return P;
}

void spring_rates(const Particles& p, const PairList& list, const ForceField& f,
                  const std::vector<double>& V, double rate, std::vector<Vec2>& dxi_t,
                  std::vector<Vec2>& dxi_r) {
  dxi_t.resize(f.contacts.size());
  dxi_r.resize(f.contacts.size());
  const double omega_inf = affine_omega(rate);
  for (std::size_t c = 0; c < f.contacts.size(); ++c) {
    const Pair& q = list.pairs()[f.contacts[c].pair];
    const PairGeometry& g = f.geometry[f.contacts[c].pair];
    const double wi = V[3 * q.i + 2] + omega_inf, wj = V[3 * q.j + 2] + omega_inf;
    dxi_t[c] = sliding_spring_rate(relative_velocity(V, q.i, q.j, g, rate), p.radius[q.i], wi,
                                   p.radius[q.j], wj, g.n);
    dxi_r[c] = rolling_spring_rate(p.radius[q.i], wi, p.radius[q.j], wj, g.n);
  }
}

double max_gap_rate(const PairList& list, const ForceField& f, const std::vector<double>& V,
                    double rate, double h_cut) {
  double m = 0;
  const auto& pairs = list.pairs();
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const PairGeometry& g = f.geometry[k];
    if (g.h > h_cut) continue;
    // dh/dt = n·(U_j' − U_i)
    m = std::max(m, std::abs(g.n.dot(relative_velocity(V, pairs[k].i, pairs[k].j, g, rate))));
  }
  return m;
}

}  // namespace thicken
