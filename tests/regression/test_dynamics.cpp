// Simulator-level regression tests (model.md §2, §7, §8): stress and power identities, force
// balance, the dilute limit, an analytic two-sphere squeeze, integrator order, Lees–Edwards
// invariance, jamming, rate control and PETSc-vs-dense agreement.
//
// Code units: a_s = F0 = 1, 6πη0 = 1 (kEta0 = 1/(6π)); t0 = 1; stresses are per unit area
// (force per length), in σ0 = F0/(6π a_s) where the code reports them (kStressUnit);
// η_r = σ_xy/(η0 ℓ_z γ̇) with ℓ_z = 1.
//
// Every identity is recomputed here from the primitives (pair geometry from the box,
// repulsion exp(−h/λ_D), Hertz k_n δ^{3/2}, lubrication_pair blocks, drag closed forms), not
// read back from the evaluation, so that a wrong sign or factor in the sums is caught.
#include "thicken/contact.hpp"
#include "thicken/drag.hpp"
#include "thicken/dynamics.hpp"
#include "thicken/jamming.hpp"
#include "thicken/lubrication.hpp"
#include "thicken/observables.hpp"
#include "thicken/packing.hpp"
#include "thicken/petsc_solver.hpp"
#include "thicken/repulsion.hpp"

#include <gtest/gtest.h>
#include <petscsys.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <string>
#include <vector>

using namespace thicken;

namespace {

double wall() {
  using namespace std::chrono;
  return duration<double>(steady_clock::now().time_since_epoch()).count();
}

double max_abs(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

double max_abs_diff(const std::vector<double>& a, const std::vector<double>& b) {
  double m = 0;
  for (std::size_t k = 0; k < a.size(); ++k) m = std::max(m, std::abs(a[k] - b[k]));
  return m;
}

// σ̃ = 60π (σ a_s = 10 F0): contacts pressed well past the repulsion, dense and frictional.
constexpr double kFrictionalStress = 60 * kPi;

// Parameters of a stress-controlled run (σ̃ in σ0) with the driver's default stiffness.
Params stress_params(double stress, double mu_s, double mu_r) {
  Params p;
  p.control = Control::stress;
  p.stress = stress;
  p.mu_s = mu_s;
  p.mu_r = mu_r;
  p.kn = default_kn(stress);
  return p;
}

Params rate_params(double rate, double mu_s, double mu_r) {
  Params p;
  p.control = Control::rate;
  p.shear_rate = rate;
  p.mu_s = mu_s;
  p.mu_r = mu_r;
  p.kn = default_kn(50 * rate);  // what io/options.cpp uses for rate control
  return p;
}

State packed_state(const Params& prm, int N, double phi, unsigned seed) {
  Params q = prm;
  q.N = N;
  q.phi = phi;
  q.seed = seed;
  const Packing pk = make_packing(packing_request(q));
  State s(prm);
  s.box = pk.box;
  s.particles = packed_particles(pk);
  return s;
}

// ---------------------------------------------------------------------------------------
// Independent reconstruction of everything velocity-independent, from the primitives.
struct Recomputed {
  Stress3 contact = Stress3::Zero(), repulsion = Stress3::Zero();
  double fx_dy = 0;        // Σ_pairs F_ij,x d_y (enters the affine part of the power)
  double lever_arm = 0;    // Σ_contacts (γ̇/2) h n × F^t, see dynamics.cpp
  std::vector<double> FP;  // 3N
  int contacts = 0;
};

Recomputed recompute(const State& s, const Evaluation& e, const Params& prm) {
  const Particles& p = s.particles;
  const auto& pairs = s.pairs.pairs();
  Recomputed r;
  r.FP.assign(3 * p.size(), 0.0);
  std::vector<int> record(pairs.size(), -1);
  for (std::size_t c = 0; c < e.forces.contacts.size(); ++c) record[e.forces.contacts[c].pair] = int(c);
  auto moment = [](const Vec2& F, const Vec2& d) {
    return Stress3(F.x() * d.x(), 0.5 * (F.x() * d.y() + F.y() * d.x()), F.y() * d.y());
  };
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const int i = pairs[k].i, j = pairs[k].j;
    const Vec2 d = s.box.separation(p.pos[i], p.pos[j]).d;
    const double dist = d.norm(), h = dist - p.radius[i] - p.radius[j];
    const Vec2 n = d / dist;
    Vec2 F = Vec2::Zero();
    double Ti = 0, Tj = 0;
    if (h <= prm.h_cut) {
      const Vec2 Frep = -std::exp(-std::max(h, prm.h_min) / prm.lambda_D) * n;  // F0 = 1
      r.repulsion += moment(Frep, d);
      F += Frep;
    }
    if (h < prm.h_r) {
      EXPECT_GE(record[k], 0) << "pair " << i << "-" << j << " at gap " << h << " has no contact record";
      if (record[k] < 0) continue;
      const ContactRecord& c = e.forces.contacts[record[k]];
      const double delta = prm.h_r - std::max(h, prm.h_min);
      const double fn = prm.kn * std::pow(delta, 1.5);
      // δ and |F^n| are recomputed from the geometry: round-off of a difference of O(1)
      // numbers only.
      EXPECT_NEAR(c.delta, delta, 1e-12);
      EXPECT_NEAR(c.fn, fn, 1e-9 * fn);
      // Springs and their forces are tangent and obey the Coulomb caps (model.md §4).
      EXPECT_NEAR(c.Ft.dot(n), 0.0, 1e-12 * (1 + c.Ft.norm()));
      EXPECT_LE(c.Ft.norm(), c.mu_s * fn * (1 + 1e-12) + 1e-300);
      EXPECT_LE(c.Fr.norm(), c.mu_r * fn * (1 + 1e-12) + 1e-300);
      const Vec2 Fc = -fn * n + c.Ft;
      const double ared = p.radius[i] * p.radius[j] / (p.radius[i] + p.radius[j]);
      Ti = p.radius[i] * cross(n, c.Ft) + ared * cross(n, c.Fr);
      Tj = p.radius[j] * cross(n, c.Ft) - ared * cross(n, c.Fr);
      r.contact += moment(Fc, d);
      F += Fc;
      r.lever_arm += 0.5 * e.rate * h * cross(n, c.Ft);
      ++r.contacts;
    } else {
      EXPECT_LT(record[k], 0) << "open pair " << i << "-" << j << " has a contact record";
    }
    r.fx_dy += F.x() * d.y();
    r.FP[3 * i] += F.x();
    r.FP[3 * i + 1] += F.y();
    r.FP[3 * i + 2] += Ti;
    r.FP[3 * j] -= F.x();
    r.FP[3 * j + 1] -= F.y();
    r.FP[3 * j + 2] += Tj;
  }
  return r;
}

// D_H = Ṽ·R_FU·Ṽ − 2γ̇ Ṽ·(R_FE:Ê) + γ̇² Ê:R_SE:Ê, summed pair by pair from lubrication_pair
// and the isolated-sphere drag/stresslet closed forms (model.md §3, §7).
double dissipation(const State& s, const Evaluation& e, const Params& prm) {
  const Particles& p = s.particles;
  const double g = e.rate;
  double D = 0;
  for (int i = 0; i < p.size(); ++i) {
    const double a = p.radius[i];
    D += a * p.U[i].squaredNorm() + (4.0 / 3.0) * a * a * a * p.W[i] * p.W[i] +
         g * g * (5.0 / 9.0) * a * a * a;
  }
  for (const Pair& q : s.pairs.pairs()) {
    const Vec2 d = s.box.separation(p.pos[q.i], p.pos[q.j]).d;
    const double h = d.norm() - p.radius[q.i] - p.radius[q.j];
    if (h > prm.h_cut) continue;
    const PairResistance r = lubrication_pair(p.radius[q.i], p.radius[q.j], d.normalized(), h,
                                              prm.lubrication());
    Vec6 v;
    v << p.U[q.i].x(), p.U[q.i].y(), p.W[q.i], p.U[q.j].x(), p.U[q.j].y(), p.W[q.j];
    // Ê:S = 2 Ê_xy S_xy = S_xy per unit γ̇ (Ê_xx = Ê_yy = 0).
    D += v.dot(r.R_FU * v) - 2 * g * v.dot(r.R_FE) + g * g * (r.R_SE[1] + r.R_SE[4]);
  }
  return D;
}

// P_P = Σ_pairs [F_ij·(U_i − U_j') + T_ij Ω_i + T_ji Ω_j]; with U_i − U_j' = Ũ_i − Ũ_j − γ̇ d_y x̂
// and Ω = W̃ + Ω∞ this is Σ_i (F^P_i·Ũ_i + T^P_i W̃_i) + Ω∞ Σ_i T^P_i − γ̇ Σ_pairs F_x d_y.
double interaction_power_from(const State& s, const Recomputed& r, double rate) {
  const Particles& p = s.particles;
  double P = 0;
  for (int i = 0; i < p.size(); ++i) {
    P += r.FP[3 * i] * p.U[i].x() + r.FP[3 * i + 1] * p.U[i].y() +
         r.FP[3 * i + 2] * (p.W[i] + affine_omega(rate));
  }
  return P - rate * r.fx_dy;
}

// Drives a state for `steps` steps; `check` sees every begin_step evaluation and its dt.
void run(Dynamics& dyn, State& s, int steps,
         const std::function<void(int, const Evaluation&, double)>& check) {
  for (int k = 0; k < steps; ++k) {
    const Evaluation& e = dyn.begin_step(s);
    const double dt = dyn.choose_dt(s, e);
    check(k, e, dt);
    // The stability limit (rejected predictors) may only shorten the displacement-rule step.
    EXPECT_LE(dyn.finish_step(s), dt);
  }
}

constexpr int kDenseN = 60;
constexpr double kDensePhi = 0.76;
constexpr unsigned kDenseSeed = 3;

}  // namespace

// -contact_springs implicit (docs/numerics.md, "Implicit contact springs"): the springs' dt k_t
// in R_FU keeps the stress balance exact and the power identity closed, and lifts the stability
// bound that the explicit springs put on dt in a dense frictional state. Each would fail if a
// part of the implicit force (its moment, its strain forcing, its strain dissipation or lever
// term) were left out or had its sign flipped.
TEST(ImplicitSprings, KeepTheStressBalanceAndThePowerIdentityAndLiftTheStabilityBound) {
  struct Outcome {
    double strain = 0, worst_stress = 0, worst_power = 0, half = 0;
    int rejections = 0, stability = 0, steps = 0;
  };
  // A dense state with rolling friction at σ̃ = 100, where the explicit springs bound dt.
  auto simulate = [](const std::string& springs, int steps) {
    Params prm = stress_params(100, 1.0, 0.5);
    prm.contact_springs = springs;
    PetscResistanceSolver solver(PETSC_COMM_WORLD, prm.pc_lag);
    Dynamics dyn(prm, solver);
    State s = packed_state(prm, 100, 0.76, 1);
    Outcome o;
    run(dyn, s, steps, [&](int k, const Evaluation& e, double dt) {
      for (const auto& [name, v] : timeseries_row(s, e, dt, prm.h_r, 0.0))
        if (std::string(name) == "stress_xy") o.worst_stress = std::max(o.worst_stress, std::abs(v / prm.stress - 1));
      o.worst_power = std::max(o.worst_power, std::abs(e.power_residual));
      if (k == steps / 2) o.half = s.box.strain;
      if (k >= steps / 2) {  // the second half: the contact network has formed
        o.rejections += dyn.rejections();
        o.stability += dyn.step_rule() == StepRule::stability;
        ++o.steps;
      }
    });
    o.strain = s.box.strain - o.half;  // over the second half
    return o;
  };
  const Outcome ex = simulate("explicit", 1200), im = simulate("implicit", 1200);
  std::printf("[measured] 1200 steps, explicit / implicit springs: strain of the second half %.4g / %.4g, stability-bound steps "
              "%d / %d, rejected predictors %d / %d, max |power residual| %.2e / %.2e, max |stress/imposed - 1| "
              "%.2e / %.2e\n",
              ex.strain, im.strain, ex.stability, im.stability, ex.rejections, im.rejections, ex.worst_power,
              im.worst_power, ex.worst_stress, im.worst_stress);
  EXPECT_LT(im.worst_stress, 1e-8);
  EXPECT_LT(im.worst_power, 1e-6);
  EXPECT_GT(ex.stability, ex.steps / 2) << "the explicit springs bound dt in this state";
  EXPECT_LT(im.stability, im.steps / 10);
  EXPECT_LE(im.rejections, ex.rejections / 10);
  EXPECT_GT(im.strain, 1.5 * ex.strain) << "longer steps: more strain in as many steps (second half)";
}

// 1. Stress identity under stress control (model.md §7).
TEST(StressControl, TotalStressEqualsImposedEveryStep) {
  const Params prm = stress_params(kFrictionalStress, 1.0, 0.3);
  PetscResistanceSolver solver(PETSC_COMM_WORLD, prm.pc_lag);
  Dynamics dyn(prm, solver);
  State s = packed_state(prm, kDenseN, kDensePhi, kDenseSeed);
  const double A = s.box.area();
  double worst = 0, worst_row = 0;
  int max_contacts = 0, steps_with_contacts = 0;
  run(dyn, s, 100, [&](int k, const Evaluation& e, double dt) {
    const Recomputed r = recompute(s, e, prm);
    const double hydro = hydrodynamic_stresslet(s.particles, s.pairs, e.forces, prm, e.V, e.rate).y();
    // In code units (F0/a_s); the imposed σ̃ is in σ0 = F0/(6π a_s).
    const double total = kEta0 * e.rate + (hydro + r.contact.y() + r.repulsion.y()) / A;
    // σ_xy = γ̇ η^E + σ^P is linear and γ̇ solves it exactly, so only round-off (and the KSP
    // residual, rtol 1e-10 with an exact Cholesky preconditioner) separates σ_xy from σ̃.
    // A wrong sign or factor 2 in any part moves it by O(1), a lost 6π by a factor 19.
    EXPECT_NEAR(total / (6 * kPi * kEta0), prm.stress / (6 * kPi), 1e-8 * prm.stress) << "step " << k;
    worst = std::max(worst, std::abs(total / (prm.stress * kStressUnit) - 1));
    // The evaluation's own parts, in σ0, agree with the recomputed ones (same round-off argument).
    EXPECT_NEAR(e.stress.contact.y(), 6 * kPi * r.contact.y() / A, 1e-10 * prm.stress) << "step " << k;
    EXPECT_NEAR(e.stress.repulsion.y(), 6 * kPi * r.repulsion.y() / A, 1e-10 * prm.stress) << "step " << k;
    EXPECT_NEAR(e.stress.solvent_xy, e.rate, 1e-14 * prm.stress);  // η0 ℓ_z γ̇ = γ̇ t0 σ0
    // The time-series row reports the same total stress and η_r = σ̃/γ̇̃.
    const Row row = timeseries_row(s, e, dt, prm.h_r, 0.0);
    for (const auto& [name, v] : row) {
      const std::string c = name;
      if (c == "stress_xy") {
        EXPECT_NEAR(v, prm.stress, 1e-8 * prm.stress) << "step " << k;
        worst_row = std::max(worst_row, std::abs(v / prm.stress - 1));
      }
      if (c == "shear_rate") { EXPECT_EQ(v, e.rate); }
      if (c == "eta_r") { EXPECT_NEAR(v, prm.stress / e.rate, 1e-8 * v); }
      if (c == "contacts") { EXPECT_EQ(v, double(r.contacts)); }
      if (c == "dt") { EXPECT_EQ(v, dt); }
    }
    EXPECT_GT(e.rate, 0.0) << "a resisting suspension flows forward under σ̃ > 0";
    max_contacts = std::max(max_contacts, r.contacts);
    steps_with_contacts += r.contacts > 0;
  });
  const Evaluation& e = dyn.begin_step(s);
  std::printf("[measured] stress identity: max |sigma/sigma~ - 1| = %.2e (row %.2e), strain %.4f, "
              "contacts at end %zu (max %d, steps with contacts %d/100)\n",
              worst, worst_row, s.box.strain, e.forces.contacts.size(), max_contacts,
              steps_with_contacts);
  // The run must exercise the frictional contact terms.
  EXPECT_GT(e.forces.contacts.size(), 0u);
}

// 2. Power identity σ_xy γ̇ A = D_H − P_P (+ friction lever arm), model.md §7.
namespace {
void check_power(const Params& prm, bool friction) {
  PetscResistanceSolver solver(PETSC_COMM_WORLD, prm.pc_lag);
  Dynamics dyn(prm, solver);
  State s = packed_state(prm, kDenseN, kDensePhi, kDenseSeed);
  const double A = s.box.area();
  double worst = 0, worst_indep = 0, max_lever = 0;
  int contacts = 0;
  run(dyn, s, 100, [&](int k, const Evaluation& e, double) {
    // Residual relative to the largest term; the identity has no time-step error, only the
    // KSP residual (rtol 1e-10, exact Cholesky PC) and round-off of sums of O(N) terms.
    EXPECT_LT(std::abs(e.power_residual), 1e-9) << "step " << k;
    worst = std::max(worst, std::abs(e.power_residual));
    // The same identity from the primitives.
    const Recomputed r = recompute(s, e, prm);
    const double D = dissipation(s, e, prm);
    const double P = interaction_power_from(s, r, e.rate);
    const double hydro = hydrodynamic_stresslet(s.particles, s.pairs, e.forces, prm, e.V, e.rate).y();
    const double lhs = (hydro + r.contact.y() + r.repulsion.y()) * e.rate;
    const double scale = std::max({std::abs(lhs), std::abs(D), std::abs(P)});
    EXPECT_GE(D, -1e-12 * scale) << "hydrodynamic dissipation must be non-negative";
    EXPECT_NEAR(lhs, D - P + r.lever_arm, 1e-9 * scale) << "step " << k;
    worst_indep = std::max(worst_indep, std::abs(lhs - (D - P + r.lever_arm)) / scale);
    EXPECT_NEAR(e.dissipation, D, 1e-9 * scale);
    EXPECT_NEAR(e.interaction_power, P, 1e-9 * scale);
    EXPECT_NEAR(e.lever_arm_power, r.lever_arm, 1e-12 * scale);
    EXPECT_NEAR(e.stress.particle().y() * kStressUnit * A * e.rate, lhs, 1e-9 * scale);  // σ0 → F0/a_s
    max_lever = std::max(max_lever, std::abs(r.lever_arm) / scale);
    if (!friction) { EXPECT_EQ(e.lever_arm_power, 0.0) << "no sliding force without friction"; }
    contacts = std::max(contacts, r.contacts);
  });
  std::printf("[measured] power identity (mu_s=%g, mu_r=%g): max |residual| = %.2e, independent %.2e, "
              "max |lever arm|/scale = %.2e, max contacts %d\n",
              prm.mu_s, prm.mu_r, worst, worst_indep, max_lever, contacts);
  EXPECT_GT(contacts, 0);
  // With friction the lever-arm term is many times the tolerance: dropping it would fail.
  if (friction) { EXPECT_GT(max_lever, 1e-7); }
}
}  // namespace

TEST(PowerIdentity, WithFriction) { check_power(stress_params(kFrictionalStress, 1.0, 0.3), true); }
TEST(PowerIdentity, Frictionless) { check_power(stress_params(kFrictionalStress, 0.0, 0.0), false); }

// 3. Force balance R_FU·Ṽ − γ̇ R_FE:Ê − F^P = 0 per particle; Σ_i F^P_i = 0.
TEST(ForceBalance, PerParticleAndNetForce) {
  const Params prm = stress_params(kFrictionalStress, 1.0, 0.3);
  PetscResistanceSolver solver(PETSC_COMM_WORLD, prm.pc_lag);
  Dynamics dyn(prm, solver);
  State s = packed_state(prm, kDenseN, kDensePhi, kDenseSeed);
  double worst = 0, worst_net = 0;
  int contacts = 0;
  run(dyn, s, 100, [&](int k, const Evaluation& e, double) {
    // begin_step left the matrix of this configuration in the solver.
    std::vector<double> RV;
    solver.multiply(e.V, RV);
    const int n = s.particles.size();
    double res = 0;
    for (int m = 0; m < 3 * n; ++m) res = std::max(res, std::abs(RV[m] - e.rate * e.rhs_E[m] - e.forces.FP[m]));
    // Scale: the two driving terms separately (they nearly cancel in dense, contact-loaded
    // regions). KSP rtol is 1e-10; the Cholesky preconditioner makes CG converge to round-off.
    const double scale = std::abs(e.rate) * max_abs(e.rhs_E) + max_abs(e.forces.FP);
    EXPECT_LT(res, 1e-9 * scale) << "step " << k;
    worst = std::max(worst, res / scale);
    // F^P from the primitives (repulsion, Hertz, friction torques with lever arms a_i, a_j, ã).
    const Recomputed r = recompute(s, e, prm);
    EXPECT_LT(max_abs_diff(r.FP, e.forces.FP), 1e-10 * max_abs(e.forces.FP)) << "step " << k;
    // Pairwise forces: Σ_i F^P_i = 0 to round-off relative to Σ_i |F^P_i|.
    Vec2 net = Vec2::Zero();
    double sum = 0;
    for (int i = 0; i < n; ++i) {
      const Vec2 F(e.forces.FP[3 * i], e.forces.FP[3 * i + 1]);
      net += F;
      sum += F.norm();
    }
    EXPECT_LT(net.norm(), 1e-10 * sum) << "step " << k;
    worst_net = std::max(worst_net, net.norm() / sum);
    contacts = std::max(contacts, r.contacts);
  });
  std::printf("[measured] force balance: max residual/scale = %.2e, |sum F^P|/sum|F^P| = %.2e\n", worst,
              worst_net);
  EXPECT_GT(contacts, 0);
}

// 4. Dilute limit. An isolated sphere carries the stresslet S = (20/3)πη0 a³ E∞, so
// S_xy = (20/3)πη0 a³ γ̇/2 = (10/3)πη0 a³ γ̇. Per unit area, σ_xy = η0 γ̇ + (10π/3)η0 γ̇ Σa³/A,
// and η_r = σ_xy/(η0 ℓ_z γ̇) = 1 + (10π/3) Σa³/A (ℓ_z = 1). With φ = Σπa²/A this is
// 1 + (10/3) φ ⟨a³⟩/⟨a²⟩.
namespace {
double dilute_eta(const Particles& p, double A) {
  double a3 = 0;
  for (double a : p.radius) a3 += a * a * a;
  return 1 + (10 * kPi / 3) * a3 / A;
}
}  // namespace

namespace {
// One sphere of radius a at (3, 7) in a 10 × 10 box.
State single_particle(const Params& prm, double a) {
  State s(prm);
  s.box.Lx = s.box.Ly = 10;
  s.particles.resize(1);
  s.particles.id[0] = 0;
  s.particles.pos[0] = Vec2(3, 7);
  s.particles.radius[0] = a;
  return s;
}
}  // namespace

// The bound that sets dt is named (docs/numerics.md, "Time-step rule"): an isolated sphere
// follows the flow, so only the strain increment (or dt_max) bounds its step; two equal
// spheres pushed apart by the repulsion move at ±u, so their gap changes at 2u and the gap
// rule, not the displacement rule, sets dt = disp_max/(2u).
TEST(StepRule, TheBoundThatSetsDtIsNamed) {
  Params prm = rate_params(1.0, 1.0, 0.0);
  PetscResistanceSolver solver(PETSC_COMM_WORLD, prm.pc_lag);
  {
    Dynamics dyn(prm, solver);
    State s = single_particle(prm, 1.0);
    const StepChoice c = dyn.choose_step(s, dyn.begin_step(s));
    EXPECT_EQ(c.rule, StepRule::strain);
    EXPECT_DOUBLE_EQ(c.dt, prm.dstrain_max);  // γ̇ = 1
    dyn.finish_step(s);
    EXPECT_EQ(dyn.step_rule(), StepRule::strain);
  }
  prm.shear_rate = 1e-9;  // dt_max (1 t0 at this stress) is below dstrain_max/γ̇
  Dynamics dyn(prm, solver);
  State s(prm);
  s.box.Lx = s.box.Ly = 20;
  s.particles.resize(2);
  for (int i : {0, 1}) {
    s.particles.id[i] = i;
    s.particles.radius[i] = 1.0;
  }
  s.particles.pos[0] = Vec2(5, 10);
  s.particles.pos[1] = Vec2(7.02, 10);  // gap 0.02 along x: repulsion, no shear to speak of
  const Evaluation& e = dyn.begin_step(s);
  const StepChoice c = dyn.choose_step(s, e);
  const double u = std::abs(e.V[0]);
  ASSERT_GT(u, 0.0);
  EXPECT_NEAR(std::abs(e.V[3]), u, 1e-9 * u);  // ±u
  EXPECT_EQ(c.rule, StepRule::gap);
  EXPECT_NEAR(c.dt, prm.disp_max / (2 * u), 1e-6 * c.dt);
  s.particles.pos[1] = Vec2(15, 10);  // beyond h_cut: nothing moves, dt_max bounds the step
  Dynamics far(prm, solver);
  const StepChoice d = far.choose_step(s, far.begin_step(s));
  EXPECT_EQ(d.rule, StepRule::dt_max);
  EXPECT_DOUBLE_EQ(d.dt, largest_step(prm));
}

TEST(DiluteLimit, SingleParticleExact) {
  for (const Control control : {Control::rate, Control::stress}) {
    Params prm = control == Control::rate ? rate_params(1.0, 1.0, 0.0) : stress_params(1.0, 1.0, 0.0);
    PetscResistanceSolver solver(PETSC_COMM_WORLD, prm.pc_lag);
    Dynamics dyn(prm, solver);
    State s = single_particle(prm, 1.4);
    for (int k = 0; k < 5; ++k) {
      const Evaluation& e = dyn.begin_step(s);
      const double eta = relative_viscosity(e.stress.total_xy(), e.rate);
      // No pairs: η_r is a closed form; only round-off.
      EXPECT_NEAR(eta, dilute_eta(s.particles, s.box.area()), 1e-12);
      EXPECT_NEAR(e.V[0], 0.0, 1e-14);  // an isolated sphere follows the flow
      EXPECT_NEAR(e.V[1], 0.0, 1e-14);
      EXPECT_NEAR(e.V[2], 0.0, 1e-14);
      if (control == Control::stress) {
        EXPECT_NEAR(e.stress.total_xy(), prm.stress, 1e-12);
      } else {
        EXPECT_EQ(e.rate, 1.0);
      }
      dyn.finish_step(s);
    }
  }
}

TEST(DiluteLimit, FivePercentWithinTwoPercent) {
  for (const Control control : {Control::rate, Control::stress}) {
    Params prm = control == Control::rate ? rate_params(1.0, 1.0, 0.0) : stress_params(1.0, 1.0, 0.0);
    PetscResistanceSolver solver(PETSC_COMM_WORLD, prm.pc_lag);
    Dynamics dyn(prm, solver);
    State s = packed_state(prm, 100, 0.05, 11);
    const double expected = dilute_eta(s.particles, s.box.area());
    // Also in the φ form: 1 + (10/3) φ ⟨a³⟩/⟨a²⟩.
    double a2 = 0, a3 = 0;
    for (double a : s.particles.radius) a2 += a * a, a3 += a * a * a;
    EXPECT_NEAR(expected, 1 + (10.0 / 3.0) * 0.05 * a3 / a2, 1e-12);
    double lo = 1e300, hi = 0;
    run(dyn, s, 50, [&](int k, const Evaluation& e, double) {
      const double eta = relative_viscosity(e.stress.total_xy(), e.rate);
      // Pair corrections (lubrication, repulsion) are O(φ²): measured +0.6% here. A factor 2
      // in the isolated stresslet moves η_r by 20%, a wrong sign by 40%.
      EXPECT_NEAR(eta, expected, 0.02 * expected) << "step " << k;
      lo = std::min(lo, eta);
      hi = std::max(hi, eta);
    });
    std::printf("[measured] dilute phi=0.05 (%s control): eta_r in [%.5f, %.5f], single-particle %.5f\n",
                control == Control::rate ? "rate" : "stress", lo, hi, expected);
  }
}

// 5. Two-sphere squeeze, analytic dynamics. Spheres 1 (left) and 2 (right) of radius a on the
// x axis, n = x̂ from 1 to 2, no shear. Normal velocities u1, u2 (no tangential motion, so no
// Y-terms and no rotation by symmetry). Force balance along n on each sphere:
//   sphere 1:  −a u1 − (X^A_11 u1 + X^A_12 u2) − F0 e^{−h/λ} = 0
//   sphere 2:  −a u2 − (X^A_21 u1 + X^A_22 u2) + F0 e^{−h/λ} = 0
// (drag 6πη0 a = a; repulsion on 1 is −F0 e^{−h/λ} n; X^A entries include s_X = 1/ξ). For
// equal spheres X^A_12 = −X^A_11 and u2 = −u1 = u, so (a + 2 X^A_11 s_X) u = F0 e^{−h/λ} and
//   dh/dt = u2 − u1 = F0 e^{−h/λ} / (a/2 + X^A_11 s_X),  X^A_11 = a g1_XA(1) = a/4, ξ = h/a.
// The ODE below solves the 2×2 system with the lubrication_functions API at every h.
namespace {

struct Squeeze {
  double a = 1.0, h0 = 0.1, L = 30.0;
  Params prm;
  Squeeze(double disp_max, Integrator integ) {
    prm = rate_params(0.0, 1.0, 0.0);
    prm.kn = default_kn(1.0);
    prm.disp_max = disp_max;
    prm.integrator = integ;
  }
  double rate(double h) const {
    const LubricationFunctions f = lubrication_functions(a, a, h, prm.lubrication());
    const double e = prm.repulsion().F0 * std::exp(-h / prm.lambda_D);
    Eigen::Matrix2d M;
    M << a + f.XA[0][0], f.XA[0][1], f.XA[1][0], a + f.XA[1][1];
    const Eigen::Vector2d u = M.lu().solve(Eigen::Vector2d(-e, e));
    return u[1] - u[0];
  }
  // RK4 from (t0, h) to t1 with steps of at most dt.
  double integrate(double t0, double h, double t1, double dt = 2e-3) const {
    const int n = std::max(1, int(std::ceil((t1 - t0) / dt)));
    const double s = (t1 - t0) / n;
    for (int k = 0; k < n; ++k) {
      const double k1 = rate(h), k2 = rate(h + 0.5 * s * k1), k3 = rate(h + 0.5 * s * k2),
                   k4 = rate(h + s * k3);
      h += s * (k1 + 2 * k2 + 2 * k3 + k4) / 6;
    }
    return h;
  }
  State initial() const {
    State s(prm);
    s.box.Lx = s.box.Ly = L;
    s.particles.resize(2);
    for (int i = 0; i < 2; ++i) {
      s.particles.id[i] = i;
      s.particles.radius[i] = a;
    }
    s.particles.pos[0] = Vec2(0.5 * L - a - 0.5 * h0, 0.5 * L);
    s.particles.pos[1] = Vec2(0.5 * L + a + 0.5 * h0, 0.5 * L);
    return s;
  }
  // Runs the simulator to time t_end; returns the largest relative error of h(t) at the
  // step times, and checks symmetry and the absence of rotation along the way.
  double max_error(double t_end, int* steps = nullptr, double* h_end = nullptr) const {
    DenseResistanceSolver solver;
    Dynamics dyn(prm, solver);
    State s = initial();
    double t_ref = 0, h_ref = h0, err = 0;
    int k = 0;
    while (s.time < t_end) {
      const Evaluation& e = dyn.begin_step(s);
      const Particles& p = s.particles;
      const double u = std::abs(p.U[0].x());
      // Symmetry U1 = −U2 and no rotation or transverse motion: exact up to round-off.
      EXPECT_NEAR(p.U[0].x(), -p.U[1].x(), 1e-12 * u) << "step " << k;
      EXPECT_LT(p.U[0].x(), 0.0) << "repulsion separates the spheres";
      EXPECT_NEAR(p.U[0].y(), 0.0, 1e-14 * u);
      EXPECT_NEAR(p.U[1].y(), 0.0, 1e-14 * u);
      EXPECT_NEAR(p.W[0], 0.0, 1e-14 * u);
      EXPECT_NEAR(p.W[1], 0.0, 1e-14 * u);
      EXPECT_EQ(e.forces.contacts.size(), 0u);
      EXPECT_EQ(e.rate, 0.0);
      dyn.finish_step(s);
      ++k;
      h_ref = integrate(t_ref, h_ref, s.time);
      t_ref = s.time;
      const double h = (s.particles.pos[1] - s.particles.pos[0]).norm() - 2 * a;
      err = std::max(err, std::abs(h - h_ref) / h_ref);
    }
    if (steps) *steps = k;
    if (h_end) *h_end = h_ref;
    return err;
  }
};

}  // namespace

TEST(Squeeze, LubricationCoefficientsAsDerived) {
  const Squeeze sq(1e-3, Integrator::heun);
  for (double h : {0.01, 0.1, 0.25}) {
    const LubricationFunctions f = lubrication_functions(1.0, 1.0, h, sq.prm.lubrication());
    // X^A_11 s_X = a g1_XA(1)/ξ = (1/4)/(h/a); X^A_12 = −X^A_11 (model.md §3): exact closed forms.
    EXPECT_NEAR(f.XA[0][0], 0.25 / h, 1e-12 / h);
    EXPECT_NEAR(f.XA[0][1], -f.XA[0][0], 1e-12 / h);
    EXPECT_NEAR(f.XA[1][1], f.XA[0][0], 1e-12 / h);
    const double closed = std::exp(-h / 0.05) / (0.5 + 0.25 / h);
    EXPECT_NEAR(sq.rate(h), closed, 1e-12 * closed);
  }
}

TEST(Squeeze, HeunFollowsTheAnalyticGap) {
  // t_end: the gap opens from 0.1 to about 0.2, where the repulsion has fallen by e^{-2}.
  const double t_end = 8.0;
  for (double dm : {1e-3, 2.5e-4}) {
    const Squeeze sq(dm, Integrator::heun);
    int steps = 0;
    double h_end = 0;
    const double err = sq.max_error(t_end, &steps, &h_end);
    std::printf("[measured] squeeze Heun disp_max=%g: max rel error of h(t) = %.2e over %d steps "
                "(h: 0.1 -> %.4f)\n", dm, err, steps, h_end);
    // Heun's global error is O(dt²) with dt = disp_max/|dh/dt|; 1e-3 relative is the required
    // accuracy; a missing factor 2 in the drag or X^A changes h(t) by ~10%.
    EXPECT_LT(err, 1e-3);
    EXPECT_GT(h_end, 0.15);
  }
}

// 8. Heun is second order, Euler first order: halving disp_max reduces Heun's error by ~4 and
// Euler's by ~2, and Heun's error is much smaller.
TEST(Integrators, HeunSecondOrderEulerFirstOrder) {
  const double t_end = 8.0;
  double e[2][2];
  for (int m = 0; m < 2; ++m)
    for (int r = 0; r < 2; ++r) {
      const Squeeze sq(r == 0 ? 1e-3 : 5e-4, m == 0 ? Integrator::heun : Integrator::euler);
      e[m][r] = sq.max_error(t_end);
    }
  const double heun_ratio = e[0][0] / e[0][1], euler_ratio = e[1][0] / e[1][1];
  std::printf("[measured] squeeze errors: Heun %.3e -> %.3e (ratio %.2f), Euler %.3e -> %.3e "
              "(ratio %.2f)\n", e[0][0], e[0][1], heun_ratio, e[1][0], e[1][1], euler_ratio);
  // Asymptotic ratios 4 and 2; the windows allow the adaptive-dt pre-asymptotic spread but
  // exclude the other order (a first-order Heun would give 2, a broken one ~1).
  EXPECT_GT(heun_ratio, 3.0);
  EXPECT_LT(heun_ratio, 5.5);
  EXPECT_GT(euler_ratio, 1.6);
  EXPECT_LT(euler_ratio, 2.5);
  EXPECT_LT(e[0][0], 0.05 * e[1][0]);
}

// 6. Jamming.
TEST(Jamming, DetectorUnit) {
  JamDetector jam(1e-5, 3);
  EXPECT_FALSE(jam.update(1.0));
  EXPECT_FALSE(jam.update(1e-6));
  EXPECT_FALSE(jam.update(-1e-6));  // |γ̇| counts
  EXPECT_EQ(jam.slow_steps(), 2);
  EXPECT_FALSE(jam.update(2e-5));   // a fast step resets the count
  EXPECT_EQ(jam.slow_steps(), 0);
  EXPECT_FALSE(jam.update(0.0));
  EXPECT_FALSE(jam.update(1e-5));   // exactly the threshold is not slow (strict <)
  EXPECT_EQ(jam.slow_steps(), 0);
  EXPECT_FALSE(jam.update(0.0));
  EXPECT_FALSE(jam.update(9.9e-6));
  EXPECT_TRUE(jam.update(-9.9e-6)); // third consecutive slow step
  EXPECT_TRUE(jam.update(0.0));     // stays jammed while slow
  EXPECT_EQ(jam.slow_steps(), 4);
  EXPECT_FALSE(jam.update(1.0));
}

namespace {

// A prestressed triangular crystal of equal spheres (a = 1): every nearest-neighbour gap is
// `gap` < h_r, so all 3N bonds are loaded Hertz contacts and, with sliding friction, the
// crystal is rigid against a small shear stress: under stress control it must arrest.
State crystal(const Params& prm, int nx, int ny, double gap) {
  State s(prm);
  const double sp = 2 + gap, row = sp * std::sqrt(3.0) / 2;
  s.box.Lx = nx * sp;
  s.box.Ly = ny * row;  // ny even: the lattice is periodic
  s.particles.resize(nx * ny);
  for (int r = 0; r < ny; ++r)
    for (int c = 0; c < nx; ++c) {
      const int i = r * nx + c;
      s.particles.id[i] = i;
      s.particles.radius[i] = 1.0;
      s.particles.pos[i] = Vec2((c + 0.5 * (r % 2) + 0.25) * sp, (r + 0.5) * row);
    }
  return s;
}

struct JamRun {
  bool jammed = false;
  int steps = 0;
  double rate_first = 0, rate_last = 0;
  double window_rate_dt = 0, window_strain = 0;  // Σ γ̇ dt and Δγ from step `window_from` on
  double contact_fraction = 0;                   // σ^contact_xy / σ̃ at the end
  double wall = 0;
};

// The driver's loop (drivers/run.cpp): begin_step, finish_step, JamDetector on the step's γ̇.
JamRun run_until_jammed(const Params& prm, ResistanceSolver& solver, State& s, int max_steps,
                        int window_from) {
  Dynamics dyn(prm, solver);
  JamDetector jam(jam_rate(prm), prm.jam_steps);
  JamRun r;
  const double t0 = wall();
  double strain_at_window = 0;
  for (int k = 0; k < max_steps; ++k) {
    const Evaluation& e = dyn.begin_step(s);
    const double rate = e.rate;
    if (k == 0) r.rate_first = rate;
    if (k == window_from) strain_at_window = s.box.strain;
    EXPECT_NEAR(e.stress.total_xy(), prm.stress, 1e-8 * prm.stress);
    r.contact_fraction = e.stress.contact.y() / prm.stress;
    const double dt = dyn.finish_step(s);
    if (k >= window_from) r.window_rate_dt += rate * dt;
    r.rate_last = rate;
    r.steps = k + 1;
    if (jam.update(rate)) {
      r.jammed = true;
      break;
    }
  }
  r.window_strain = s.box.strain - strain_at_window;
  r.wall = wall() - t0;
  return r;
}

// The time series' γ̇ must be the rate at which the strain advances: Σ γ̇ dt = Δγ up to the
// O(dt) difference between the step-start rate and Heun's mean rate (10% allowed).
void expect_rate_consistent(const JamRun& r) {
  EXPECT_NEAR(r.window_strain, r.window_rate_dt, 0.1 * std::abs(r.window_rate_dt) + 1e-12)
      << "reported shear rates integrate to " << r.window_rate_dt << " but the strain advanced by "
      << r.window_strain;
}

}  // namespace

// With the step bounded below the contact network's relaxation time, the crystal arrests:
// γ̇ decays geometrically and the detector fires, with the whole stress carried by contacts.
TEST(Jamming, CrystalJamsWithStableStep) {
  Params prm = stress_params(kFrictionalStress, 1.0, 0.5);
  prm.dt_max = 1e-5;  // below 2τ of the stiffest mode (τ ≈ 1e-5, measured: no oscillation)
  DenseResistanceSolver solver;
  State s = crystal(prm, 4, 4, 0.0025);
  const JamRun r = run_until_jammed(prm, solver, s, 2000, 100);
  std::printf("[measured] crystal, dt_max = 1e-5: jammed %d after %d steps (%.2f s), strain %.3e, "
              "rate %.3e -> %.3e, contact stress %.4f of imposed\n",
              r.jammed, r.steps, r.wall, s.box.strain, r.rate_first, r.rate_last, r.contact_fraction);
  EXPECT_TRUE(r.jammed);
  EXPECT_LT(std::abs(r.rate_last), jam_rate(prm));
  EXPECT_LT(s.box.strain, 1e-3);  // elastic strain only, σ̃/G ~ 1e-4
  EXPECT_GT(r.contact_fraction, 0.99);
  expect_rate_consistent(r);
}

// KNOWN FAILURE (bug in src/integrate/dynamics.cpp, Dynamics::choose_dt): the same crystal
// with the default step control never jams. dt = disp_max / max|v| grows as the motion
// decays until dt reaches the explicit stability limit of the stiff contact mode (Heun:
// amplification 1 − z + z²/2 = 1 at z = dt/τ = 2); there the predictor's γ̇ is the mirror
// of the start γ̇, the state stops changing, and the reported γ̇ stays at ~1.3e-4 forever
// (measured: constant over thousands of steps, strain frozen at 1.6e-4). A run would spin.
TEST(Jamming, CrystalJamsWithDefaultStep) {
  const Params prm = stress_params(kFrictionalStress, 1.0, 0.5);
  DenseResistanceSolver solver;
  State s = crystal(prm, 4, 4, 0.0025);
  const JamRun r = run_until_jammed(prm, solver, s, 3000, 1000);
  std::printf("[measured] crystal, default step: jammed %d after %d steps (%.2f s), strain %.3e, "
              "rate %.3e -> %.3e; window: sum(rate dt) = %.3e, strain advance = %.3e\n",
              r.jammed, r.steps, r.wall, s.box.strain, r.rate_first, r.rate_last, r.window_rate_dt,
              r.window_strain);
  EXPECT_TRUE(r.jammed);
  if (!r.jammed) expect_rate_consistent(r);
}

// KNOWN FAILURE (same bug): the brief's dense case φ = 0.82, μ_s = 1, μ_r = 0.5, σ̃ = 100,
// N = 60 with default settings locks into the same oscillation after ~300 steps with a
// reported γ̇ ≈ −0.14 (negative under a positive stress; scales with disp_max: −0.034 at
// disp_max/4; Euler alternates sign every step) while the strain stays at 5.9e-3.
TEST(Jamming, DensePackingReportsTheRateTheStrainAdvancesAt) {
  const Params prm = stress_params(10 * kFrictionalStress, 1.0, 0.5);
  PetscResistanceSolver solver(PETSC_COMM_WORLD, prm.pc_lag);
  State s = packed_state(prm, 60, 0.82, 5);
  const JamRun r = run_until_jammed(prm, solver, s, 800, 400);
  std::printf("[measured] phi=0.82 sigma=100 mu_r=0.5 N=60: jammed %d after %d steps (%.2f s), strain %.4e, "
              "rate %.3e -> %.3e; window: sum(rate dt) = %.3e, strain advance = %.3e\n",
              r.jammed, r.steps, r.wall, s.box.strain, r.rate_first, r.rate_last, r.window_rate_dt,
              r.window_strain);
  if (!r.jammed) expect_rate_consistent(r);
}

// 7. Rate control.
TEST(RateControl, ImposedRateAndStressParts) {
  const Params prm = rate_params(1.0, 1.0, 0.3);
  PetscResistanceSolver solver(PETSC_COMM_WORLD, prm.pc_lag);
  Dynamics dyn(prm, solver);
  State s = packed_state(prm, kDenseN, kDensePhi, kDenseSeed);
  const double A = s.box.area();
  run(dyn, s, 40, [&](int k, const Evaluation& e, double dt) {
    const Recomputed r = recompute(s, e, prm);
    const double hydro = hydrodynamic_stresslet(s.particles, s.pairs, e.forces, prm, e.V, e.rate).y();
    const double particle = (hydro + r.contact.y() + r.repulsion.y()) / A;  // F0/a_s
    const Row row = timeseries_row(s, e, dt, prm.h_r, 0.0);
    for (const auto& [name, v] : row) {
      const std::string c = name;
      if (c == "shear_rate") { EXPECT_EQ(v, 1.0); }
      // Round-off of the stress sums only; the row's stresses are in σ0 = F0/(6π a_s).
      if (c == "stress_xy") { EXPECT_NEAR(v, 1.0 + 6 * kPi * particle, 1e-10 * std::abs(v)) << "step " << k; }
      if (c == "stress_solvent") { EXPECT_NEAR(v, 1.0, 1e-15); }
      if (c == "eta_r") { EXPECT_NEAR(v, (kEta0 + particle) / kEta0, 1e-10 * v); }
    }
    // Force balance holds under rate control too.
    std::vector<double> RV;
    solver.multiply(e.V, RV);
    double res = 0;
    for (std::size_t m = 0; m < RV.size(); ++m) res = std::max(res, std::abs(RV[m] - e.rhs_E[m] - e.forces.FP[m]));
    EXPECT_LT(res, 1e-9 * (max_abs(e.rhs_E) + max_abs(e.forces.FP)));
    EXPECT_LT(std::abs(e.power_residual), 1e-9);
  });
  // Constant γ̇ = 1: the strain equals the time (round-off of the summed increments).
  EXPECT_GT(s.time, 0.0);
  EXPECT_NEAR(s.box.strain, s.time, 1e-12);
}

TEST(RateControl, SameConfigurationSameStress) {
  const Params ps = stress_params(kFrictionalStress, 1.0, 0.3);
  PetscResistanceSolver solver(PETSC_COMM_WORLD, ps.pc_lag);
  Dynamics dyn(ps, solver);
  State s = packed_state(ps, kDenseN, kDensePhi, kDenseSeed);
  run(dyn, s, 40, [](int, const Evaluation&, double) {});
  State copy = s;  // identical configuration, springs and pair list
  const Evaluation& es = dyn.begin_step(s);
  ASSERT_GT(es.forces.contacts.size(), 0u);
  Params pr = ps;
  pr.control = Control::rate;
  pr.shear_rate = es.rate;  // same k_n as the stress run
  PetscResistanceSolver solver_r(PETSC_COMM_WORLD, pr.pc_lag);
  Dynamics dyn_r(pr, solver_r);
  const Evaluation& er = dyn_r.begin_step(copy);
  // Same configuration and rate: σ_xy is σ̃ up to the two KSP solves (rtol 1e-10) and round-off.
  EXPECT_NEAR(er.stress.total_xy(), ps.stress, 1e-8 * ps.stress);
  EXPECT_NEAR(relative_viscosity(er.stress.total_xy(), er.rate),
              relative_viscosity(es.stress.total_xy(), es.rate), 1e-8 * ps.stress / es.rate);
  EXPECT_LT(max_abs_diff(er.V, es.V), 1e-9 * max_abs(es.V));
  EXPECT_EQ(er.forces.contacts.size(), es.forces.contacts.size());
  std::printf("[measured] rate control at stress-control rate %.6g: sigma_xy = %.12g (imposed %g)\n",
              es.rate, er.stress.total_xy(), ps.stress);
}

// 9. Lees–Edwards: a pair across the sheared boundary behaves exactly like the same pair
// inside the box.
namespace {

struct LEPair {
  Params prm = stress_params(kFrictionalStress, 1.0, 0.3);
  double L = 12, strain = 0.37;
  double ai = 1.0, aj = 1.4, h = 0.003, theta = 50 * kPi / 180;
  Vec2 d() const { return (ai + aj + h) * Vec2(std::cos(theta), std::sin(theta)); }
  // i at ri; j placed at the image ri + d, mapped back into the box.
  State make(const Vec2& ri) const {
    State s(prm);
    s.box.Lx = s.box.Ly = L;
    s.box.strain = strain;
    s.particles.resize(2);
    s.particles.id = {0, 1};
    s.particles.radius = {ai, aj};
    s.particles.pos[0] = ri;
    Vec2 rj = ri + d();
    s.box.wrap(rj);
    s.particles.pos[1] = rj;
    s.pairs.update(s.box, s.particles, true);
    EXPECT_EQ(s.pairs.pairs().size(), 1u);
    // A loaded contact: springs set so that friction forces and torques act.
    Pair& q = s.pairs.pairs()[0];
    const Vec2 t = perp(d().normalized());
    q.contact = true;
    q.springs.xi_t = 1e-4 * t;
    q.springs.xi_r = -5e-5 * t;
    return s;
  }
};

}  // namespace

TEST(LeesEdwards, PairAcrossBoundaryEqualsPairInside) {
  const LEPair le;
  const Vec2 inside(5.0, 5.2), across_y(5.0, 11.2), across_x(11.0, 5.2), corner(1.0, 11.2);
  DenseResistanceSolver s0, s1;
  State ref = le.make(inside);
  ASSERT_LT(ref.particles.pos[1].y(), le.L);  // really inside: no crossing
  ASSERT_NEAR(ref.particles.pos[1].y() - ref.particles.pos[0].y(), le.d().y(), 1e-12);
  double worst_F = 0, worst_V = 0, worst_h = 0;
  int crossings_checked = 0;
  for (const Vec2& start : {across_y, across_x, corner}) {
    State s = le.make(start);
    ++crossings_checked;
    const auto sep = s.box.separation(s.particles.pos[0], s.particles.pos[1]);
    EXPECT_NEAR((sep.d - le.d()).norm(), 0.0, 1e-12);
    State r = ref;
    Dynamics d1(le.prm, s1);
    Dynamics d0r(le.prm, s0);
    for (int k = 0; k < 30; ++k) {
      const Evaluation& e0 = d0r.begin_step(r);
      const Evaluation& e1 = d1.begin_step(s);
      const double F = max_abs(e0.forces.FP);
      // Same physics, coordinates differing by O(L): round-off ~1e-15 L relative.
      EXPECT_LT(max_abs_diff(e0.forces.FP, e1.forces.FP), 1e-10 * F) << "step " << k;
      EXPECT_NEAR(e0.rate, e1.rate, 1e-10 * std::abs(e0.rate)) << "step " << k;
      EXPECT_LT(max_abs_diff(e0.V, e1.V), 1e-10 * max_abs(e0.V)) << "step " << k;
      worst_F = std::max(worst_F, max_abs_diff(e0.forces.FP, e1.forces.FP) / F);
      worst_V = std::max(worst_V, max_abs_diff(e0.V, e1.V) / max_abs(e0.V));
      const double S = std::abs(le.prm.stress);
      EXPECT_LT((e0.stress.hydrodynamic - e1.stress.hydrodynamic).norm(), 1e-10 * S);
      EXPECT_LT((e0.stress.contact - e1.stress.contact).norm(), 1e-10 * S);
      EXPECT_LT((e0.stress.repulsion - e1.stress.repulsion).norm(), 1e-10 * S);
      EXPECT_NEAR(e0.power_residual, 0.0, 1e-9);
      EXPECT_NEAR(e1.power_residual, 0.0, 1e-9);
      // Relative velocities and spring rates at the contact (image velocity of j used).
      std::vector<Vec2> t0, r0, t1, r1;
      spring_rates(r.particles, r.pairs, e0.forces, e0.V, e0.rate, t0, r0);
      spring_rates(s.particles, s.pairs, e1.forces, e1.V, e1.rate, t1, r1);
      ASSERT_EQ(t0.size(), t1.size());
      for (std::size_t c = 0; c < t0.size(); ++c) {
        EXPECT_LT((t0[c] - t1[c]).norm(), 1e-10 * (t0[c].norm() + 1e-12 * std::abs(e0.rate)));
        EXPECT_LT((r0[c] - r1[c]).norm(), 1e-10 * (r0[c].norm() + 1e-12 * std::abs(e0.rate)));
      }
      EXPECT_NEAR(max_gap_rate(r.pairs, e0.forces, e0.V, e0.rate, le.prm.h_cut),
                  max_gap_rate(s.pairs, e1.forces, e1.V, e1.rate, le.prm.h_cut),
                  1e-10 * max_abs(e0.V));
      if (k == 0) {
        ASSERT_EQ(e0.forces.contacts.size(), 1u);
        EXPECT_GT(e0.forces.contacts[0].Ft.norm(), 0.0);
      }
      d0r.finish_step(r);
      d1.finish_step(s);
      // The gaps and springs stay identical as the pair moves (and crosses the boundary).
      const PairGeometry g0 = pair_geometry(r.box, r.particles, 0, 1);
      const PairGeometry g1 = pair_geometry(s.box, s.particles, 0, 1);
      EXPECT_NEAR(g0.h, g1.h, 1e-11) << "step " << k;
      worst_h = std::max(worst_h, std::abs(g0.h - g1.h));
      EXPECT_LT((g0.d - g1.d).norm(), 1e-11) << "step " << k;
      EXPECT_LT((r.pairs.pairs()[0].springs.xi_t - s.pairs.pairs()[0].springs.xi_t).norm(),
                1e-10 * r.pairs.pairs()[0].springs.xi_t.norm() + 1e-18);
      EXPECT_NEAR(r.box.strain, s.box.strain, 1e-13);
    }
    EXPECT_GT(s.box.strain, le.strain);
  }
  std::printf("[measured] Lees-Edwards (%d placements x 30 steps, strain %.2f): max rel |dF^P| %.1e, "
              "|dV| %.1e, max |dh| %.1e\n", crossings_checked, le.strain, worst_F, worst_V, worst_h);
}

// 10. PETSc and dense solvers agree on the same configuration.
TEST(Solvers, PetscEqualsDense) {
  const Params prm = stress_params(kFrictionalStress, 1.0, 0.3);
  PetscResistanceSolver petsc(PETSC_COMM_WORLD, prm.pc_lag);
  Dynamics dyn(prm, petsc);
  State s = packed_state(prm, kDenseN, kDensePhi, kDenseSeed);
  run(dyn, s, 40, [](int, const Evaluation&, double) {});
  State copy = s;
  const Evaluation& ep = dyn.begin_step(s);
  DenseResistanceSolver dense;
  Dynamics dyn_d(prm, dense);
  const Evaluation& ed = dyn_d.begin_step(copy);
  ASSERT_GT(ed.forces.contacts.size(), 0u);
  // Both are direct to round-off (PETSc: its fresh Cholesky factor applied to both systems); 1e-9 relative
  // is the brief's tolerance and far below any assembly error.
  EXPECT_NEAR(ep.rate, ed.rate, 1e-9 * std::abs(ed.rate));
  EXPECT_LT(max_abs_diff(ep.V, ed.V), 1e-9 * max_abs(ed.V));
  EXPECT_LT(max_abs_diff(ep.VE, ed.VE), 1e-9 * max_abs(ed.VE));
  EXPECT_LT(max_abs_diff(ep.VP, ed.VP), 1e-9 * max_abs(ed.VP));
  // The assembled matrices act identically.
  std::vector<double> y_p, y_d;
  petsc.multiply(ed.V, y_p);
  dense.multiply(ed.V, y_d);
  EXPECT_LT(max_abs_diff(y_p, y_d), 1e-12 * max_abs(y_d));
  // The dense matrix is symmetric positive definite (model.md §2).
  const Eigen::MatrixXd& R = dense.matrix();
  EXPECT_LT((R - R.transpose()).cwiseAbs().maxCoeff(), 1e-12 * R.cwiseAbs().maxCoeff());
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(R).eigenvalues().minCoeff(), 0.0);
  std::printf("[measured] PETSc vs dense: rate %.15g vs %.15g, max |dV|/max|V| = %.2e\n", ep.rate,
              ed.rate, max_abs_diff(ep.V, ed.V) / max_abs(ed.V));
}

namespace {

// A chain of n particles whose gaps close by the factor exp(−0.02 a (1 + i mod 3)) at assembly a.
void assemble_chain(ResistanceSolver& solver, int n, int a) {
  std::vector<PairIndex> pattern;
  for (int i = 0; i + 1 < n; ++i) pattern.emplace_back(i, i + 1);
  solver.begin_assembly(n, {}, pattern, a == 0);
  for (int i = 0; i < n; ++i) solver.add_self(i, drag_translation(1.0), drag_rotation(1.0));
  for (int i = 0; i + 1 < n; ++i) {
    const double h = 0.05 * (1.0 + 0.5 * std::sin(0.3 * i)) * std::exp(-0.02 * a * (1 + i % 3));
    const Vec2 nrm(std::cos(0.4 * i), std::sin(0.4 * i));
    solver.add_pair(i, i, i + 1, lubrication_pair(1.0, 1.0, nrm, h, LubricationParams{}).R_FU);
  }
  solver.end_assembly();
}

double norm2(const std::vector<double>& v, std::size_t n) {
  double s = 0;
  for (std::size_t k = 0; k < n; ++k) s += v[k] * v[k];
  return std::sqrt(s);
}

// The true residual |b − R x| of the first 3n entries.
double residual(ResistanceSolver& solver, const std::vector<double>& b, const std::vector<double>& x, int n) {
  std::vector<double> Rx;
  solver.multiply(x, Rx);
  for (int k = 0; k < 3 * n; ++k) Rx[k] -= b[k];
  return norm2(Rx, 3 * n);
}

}  // namespace

// The adaptive lag (-thicken_pc_lag 0) on a chain whose gaps close a little at every assembly: a
// factorisation counted as `cost` CG iterations, the rule keeps a factor while its lagged solves
// cost less than refactorising. A negligible cost refactorises at every assembly but the probes
// (lagged tries, rarer each time one does not pay), a huge one never; cost 10 lies between and is cheaper,
// counted in those units, than both.
TEST(Solvers, AdaptiveLagRefactorisesWhenItPays) {
  const int n = 40, assemblies = 60;
  struct Outcome {
    long factorisations, extra_iterations;
    double cost;  // factorisations × 10 + extra iterations
  };
  auto run = [&](double cost) {
    PetscResistanceSolver solver(PETSC_COMM_WORLD, 0, cost);
    std::vector<double> b(3 * n), x;
    for (int k = 0; k < 3 * n; ++k) b[k] = std::sin(0.7 * k);
    long extra = 0;
    for (int a = 0; a < assemblies; ++a) {
      assemble_chain(solver, n, a);
      for (int rhs = 0; rhs < 2; ++rhs) extra += std::max(0, solver.solve(b, x, "chain").iterations - 1);
    }
    return Outcome{solver.factorisations(), extra, 10.0 * solver.factorisations() + extra};
  };
  const Outcome always = run(1e-9), never = run(1e9), adaptive = run(10);
  std::printf("[measured] factorisations / extra CG iterations: cost 1e-9 %ld/%ld, cost 1e9 %ld/%ld, cost 10 %ld/%ld\n",
              always.factorisations, always.extra_iterations, never.factorisations, never.extra_iterations,
              adaptive.factorisations, adaptive.extra_iterations);
  // Lagged tries that do not pay back off: the second assembly, then after 16 and 32 factorised
  // cycles (a fixed 8 would try 7 times in 60 assemblies).
  EXPECT_EQ(always.factorisations, assemblies - 3);
  EXPECT_EQ(never.factorisations, 1);
  EXPECT_GT(adaptive.factorisations, 1);
  EXPECT_LT(adaptive.factorisations, assemblies / 2);
  EXPECT_LT(adaptive.cost, always.cost);
  EXPECT_LT(adaptive.cost, never.cost);
}

// With a fresh factor both systems of an evaluation are solved in one application of it; with a
// lagged one each is CG from its warm start, solved as a correction, which must stop at
// |b − R x| ≤ 10⁻⁷ |b| (the true residual) and not iterate from a start that already meets it.
TEST(Solvers, TwoRightHandSidesAndWarmStartsMeetTheTolerance) {
  const int n = 40;
  PetscResistanceSolver petsc(PETSC_COMM_WORLD, 1000);  // factorise the first assembly only
  petsc.set_relative_tolerance(1e-7);  // the default (the test binaries' own is 1e-12)
  DenseResistanceSolver dense;
  std::vector<double> b1(3 * n), b2(3 * n), x1, x2, r1, r2;
  for (int k = 0; k < 3 * n; ++k) b1[k] = std::sin(0.7 * k), b2[k] = std::cos(1.3 * k) + 0.2;
  for (int a : {0, 6}) {
    assemble_chain(petsc, n, a);
    assemble_chain(dense, n, a);
    dense.solve(b1, r1, "reference 1");
    dense.solve(b2, r2, "reference 2");
    const auto [s1, s2] = petsc.solve_two(b1, x1, "first", b2, x2, "second");
    if (a == 0) {  // the fresh factor: exact to round-off
      EXPECT_EQ(s1.iterations, 1);
      EXPECT_EQ(s2.iterations, 1);
      EXPECT_LT(max_abs_diff(x1, r1), 1e-12 * max_abs(r1));
      EXPECT_LT(max_abs_diff(x2, r2), 1e-12 * max_abs(r2));
      EXPECT_LT(s1.residual, 1e-13 * norm2(b1, 3 * n));
      EXPECT_NEAR(s1.residual, residual(petsc, b1, x1, n), 1e-14 * norm2(b1, 3 * n));
      continue;
    }
    // Six assemblies on, the first factor needs CG iterations from the warm starts.
    EXPECT_GE(s1.iterations, 2);
    EXPECT_GE(s2.iterations, 2);
    const double res1 = residual(petsc, b1, x1, n), res2 = residual(petsc, b2, x2, n);
    EXPECT_LE(res1, 1e-7 * norm2(b1, 3 * n) * (1 + 1e-6));
    EXPECT_LE(res2, 1e-7 * norm2(b2, 3 * n) * (1 + 1e-6));
    EXPECT_NEAR(s1.residual, res1, 1e-3 * res1);  // the reported residual is the true one
    EXPECT_GT(res1, 1e-7 / 30 * norm2(b1, 3 * n));  // and CG stopped at it (≈ 10× per iteration)
    std::printf("[measured] lagged solves: %d and %d iterations, |b - R x|/|b| = %.2e, %.2e\n", s1.iterations,
                s2.iterations, res1 / norm2(b1, 3 * n), res2 / norm2(b2, 3 * n));
    // From its own solution the start meets the tolerance: no iteration, nothing changed.
    const std::vector<double> before = x1;
    EXPECT_EQ(petsc.solve(b1, x1, "again").iterations, 0);
    EXPECT_EQ(x1, before);
  }
  EXPECT_EQ(petsc.factorisations(), 1);
}

// The Heun predictor's solves run at 10 × -ksp_rtol by default (its solution enters the step
// with weight ½; docs/performance.md), at -predictor_rtol where that is given, and the solves at
// the start of a step at -ksp_rtol again.
TEST(Solvers, ThePredictorSolvesAtTenTimesTheConfiguredTolerance) {
  struct Recording : DenseResistanceSolver {
    std::vector<std::pair<double, double>> calls;
    void set_relative_tolerance(double rtol, double looser) override { calls.emplace_back(rtol, looser); }
  };
  for (const double given : {0.0, 3e-5}) {
    Params prm = stress_params(kFrictionalStress, 1.0, 0.3);
    prm.predictor_rtol = given;
    Recording solver;
    Dynamics dyn(prm, solver);
    State s = packed_state(prm, 20, 0.7, kDenseSeed);
    dyn.begin_step(s);
    dyn.finish_step(s);
    ASSERT_EQ(solver.calls.size(), 2u);
    EXPECT_EQ(solver.calls[0], std::make_pair(given, given > 0 ? 1.0 : 10.0));
    EXPECT_EQ(solver.calls[1], std::make_pair(0.0, 1.0));
  }
  // The PETSc solver stops a lagged solve at max(rtol, looser × -ksp_rtol), here 10⁻¹²:
  // CG cuts the residual by about 10 per iteration, so it stops within 30× of that tolerance.
  const int n = 40;
  PetscResistanceSolver petsc(PETSC_COMM_WORLD, 1000);  // factorise the first assembly only
  std::vector<double> b(3 * n), x;
  for (int k = 0; k < 3 * n; ++k) b[k] = std::sin(0.7 * k);
  assemble_chain(petsc, n, 0);
  petsc.solve(b, x, "fresh");
  assemble_chain(petsc, n, 6);
  for (const auto& [rtol, looser, expected] : {std::tuple{0.0, 1e6, 1e-6}, std::tuple{1e-5, 10.0, 1e-5},
                                               std::tuple{0.0, 1.0, 1e-12}}) {
    petsc.set_relative_tolerance(rtol, looser);
    std::vector<double> start(3 * n, 0.0);
    const SolveStats st = petsc.solve(b, start, "lagged");
    const double relative = residual(petsc, b, start, n) / norm2(b, 3 * n);
    std::printf("[measured] rtol %g, looser %g: |b - R x|/|b| = %.2e in %d iterations\n", rtol, looser, relative,
                st.iterations);
    EXPECT_LE(relative, expected * (1 + 1e-6));
    EXPECT_GT(relative, expected / 30);
  }
}

// A right-hand side much smaller than the previous one (in a run: the strain forcing R_FE:Ê of a
// symmetric crystal, which cancels to round-off) once made the warm-started KSP stop with
// DIVERGED_DTOL after 0 iterations: the warm start is dropped when it is worse than none.
TEST(Solvers, PetscWarmStartWithSmallRightHandSide) {
  const int n = 3;
  const std::vector<PairIndex> pattern = {{0, 1}, {1, 2}};
  const PairResistance r01 = lubrication_pair(1.0, 1.4, Vec2(1, 0), 0.01, LubricationParams{});
  const PairResistance r12 = lubrication_pair(1.4, 1.0, Vec2(0, 1), 0.02, LubricationParams{});
  PetscResistanceSolver petsc(PETSC_COMM_WORLD, 1);
  DenseResistanceSolver dense;
  for (ResistanceSolver* solver : {static_cast<ResistanceSolver*>(&petsc), static_cast<ResistanceSolver*>(&dense)}) {
    solver->begin_assembly(n, {}, pattern, true);
    for (int i = 0; i < n; ++i) solver->add_self(i, drag_translation(1.0), drag_rotation(1.0));
    solver->add_pair(0, 0, 1, r01.R_FU);
    solver->add_pair(1, 1, 2, r12.R_FU);
    solver->end_assembly();
  }
  std::vector<double> b(3 * n);
  for (int k = 0; k < 3 * n; ++k) b[k] = 1.0 + 0.1 * k;
  std::vector<double> x_ref, x;
  dense.solve(b, x_ref, "reference");
  petsc.solve(b, x, "first");
  EXPECT_LT(max_abs_diff(x, x_ref), 1e-9 * max_abs(x_ref));
  // Same matrix, a right-hand side 1e-9 as large, warm-started from the previous solution.
  std::vector<double> b_small(b), x_small_ref;
  for (double& v : b_small) v *= 1e-9;
  dense.solve(b_small, x_small_ref, "reference (small)");
  EXPECT_NO_THROW(petsc.solve(b_small, x, "small right-hand side"));
  EXPECT_LT(max_abs_diff(x, x_small_ref), 1e-9 * max_abs(x_small_ref));

  // In a run: the symmetric crystal (R_FE:Ê cancels to round-off) with disp_max = 2.5e-4
  // aborts in the second step's strain-driven solve (measured: DIVERGED_DTOL, 0 iterations).
  Params prm = stress_params(kFrictionalStress, 1.0, 0.5);
  prm.disp_max = 2.5e-4;
  PetscResistanceSolver solver(PETSC_COMM_WORLD, prm.pc_lag);
  Dynamics dyn(prm, solver);
  State s = crystal(prm, 4, 4, 0.0025);
  EXPECT_NO_THROW(for (int k = 0; k < 5; ++k) {
    dyn.begin_step(s);
    dyn.finish_step(s);
  });
}
