#include "thicken/dynamics.hpp"
#include "thicken/stages.hpp"
#include <algorithm>
#include <cmath>
#include <tuple>

namespace thicken {

namespace {

// The Heun predictor's default tolerance, against -ksp_rtol (-predictor_rtol 0).
constexpr double kPredictorLooser = 10;

void combine(const std::vector<double>& a, double ca, const std::vector<double>& b,
             std::vector<double>& out) {
  out.resize(a.size());
  for (std::size_t k = 0; k < a.size(); ++k) out[k] = ca * a[k] + b[k];
}

// This rank's share of a·b: its first n entries (3 per owned particle).
double dot(const std::vector<double>& a, const std::vector<double>& b, int n) {
  double s = 0;
  for (int k = 0; k < n; ++k) s += a[k] * b[k];
  return s;
}

Stress3 global_sum(const Domain& d, Stress3 x) {
  d.sum(x.data(), 3);
  return x;
}

}  // namespace

void Dynamics::evaluate(State& s, bool pattern_changed, bool with_power, Evaluation& e) {
  Particles& p = s.particles;
  const int n = p.size(), owned = p.owned();
  const double A = s.box.area();
  {
    StageScope stage(Stage::assembly);
    evaluate_forces(s.box, p, s.pairs, prm_, e.forces);
    s.pairs.indices(pattern_);
    solver_.begin_assembly(owned, domain_.rows(), pattern_, pattern_changed);
    assemble_resistance(p, s.pairs, e.forces, prm_, solver_, e.rhs_E, e.stresslets, spring_dt());
    solver_.end_assembly();
  }
  StageScope stage(Stage::solve);  // the solves and the stresses that follow from them

  if (e.VE.size() != e.rhs_E.size()) {
    e.VE.assign(3 * n, 0.0);
    e.VP.assign(3 * n, 0.0);
  }
  // Sums over the system: this rank's share, then the sum over ranks.
  e.forces.contact_moment = global_sum(domain_, e.forces.contact_moment);
  e.forces.repulsion_moment = global_sum(domain_, e.forces.repulsion_moment);
  if (prm_.control == Control::stress) solve_at_stress(s, A, e);
  else solve_at_rate(s, A, n, e);

  // Stresses in σ0 (types.hpp): the solvent's η0 ℓ_z γ̇ is γ̇ t0 σ0.
  StressParts& st = e.stress;
  st.solvent_xy = e.rate;
  st.contact = e.forces.contact_moment / (A * kStressUnit);
  st.repulsion = e.forces.repulsion_moment / (A * kStressUnit);
  if (prm_.control == Control::rate) {
    e.eta_E = 0;  // not separated under rate control
    e.sigma_P = st.particle().y();
  }

  for (int i = 0; i < n; ++i) {
    p.U[i] = Vec2(e.V[3 * i], e.V[3 * i + 1]);
    p.W[i] = e.V[3 * i + 2];
  }
  if (with_power) power_balance(s, A, e);
}

double Dynamics::spring_dt() const { return implicit_springs_ ? last_dt_ : 0.0; }

void Dynamics::solve_at_stress(const State& s, double A, Evaluation& e) {
  // γ̇ = (σ − σ^P)/η^E with σ_xy = γ̇ η^E + σ^P (model.md §7): two solves, one matrix.
  const Stress3 moments = e.forces.contact_moment + e.forces.repulsion_moment;
  std::tie(e.solve_E, e.solve_P) = solver_.solve_two(e.rhs_E, e.VE, "strain-driven (R_FU V^E = R_FE:E)",
                                                     e.forces.FP, e.VP, "force-driven (R_FU V^P = F^P)");
  domain_.refresh_field(e.VE);
  domain_.refresh_field(e.VP);
  const Stress3 SE = global_sum(domain_, hydrodynamic_stresslet(e.stresslets, e.VE, 1.0));
  const Stress3 SP = global_sum(domain_, hydrodynamic_stresslet(e.stresslets, e.VP, 0.0));
  // The implicit springs' force moments, linear in (V, γ̇) like the stresslets.
  Stress3 CE = Stress3::Zero(), CP = Stress3::Zero();
  if (spring_dt() > 0) {
    CE = global_sum(domain_, implicit_spring_sums(s.particles, s.pairs, e.forces, spring_dt(), e.VE, 1.0).moment);
    CP = global_sum(domain_, implicit_spring_sums(s.particles, s.pairs, e.forces, spring_dt(), e.VP, 0.0).moment);
  }
  e.eta_E = (kEta0 + (SE.y() + CE.y()) / A) / kStressUnit;
  e.sigma_P = (SP.y() + CP.y() + moments.y()) / (A * kStressUnit);
  e.rate = (prm_.stress - e.sigma_P) / e.eta_E;
  combine(e.VE, e.rate, e.VP, e.V);
  if (spring_dt() > 0) e.forces.contact_moment += e.rate * CE + CP;
  // The stresslets are linear in (V, γ̇).
  e.stress.hydrodynamic = (e.rate * SE + SP) / (A * kStressUnit);
}

void Dynamics::solve_at_rate(const State& s, double A, int n, Evaluation& e) {
  // One solve with the combined right-hand side (n: the local particles, ghosts included).
  e.rate = prm_.shear_rate;
  combine(e.rhs_E, e.rate, e.forces.FP, e.VP);  // VP as scratch for the rhs
  e.V.resize(3 * n);
  e.solve_P = solver_.solve(e.VP, e.V, "rate-controlled (R_FU V = γ̇ R_FE:E + F^P)");
  domain_.refresh_field(e.V);
  e.solve_E = {};
  std::fill(e.VP.begin(), e.VP.end(), 0.0);
  e.stress.hydrodynamic = global_sum(domain_, hydrodynamic_stresslet(e.stresslets, e.V, e.rate)) / (A * kStressUnit);
  if (spring_dt() > 0)
    e.forces.contact_moment +=
        global_sum(domain_, implicit_spring_sums(s.particles, s.pairs, e.forces, spring_dt(), e.V, e.rate).moment);
}

void Dynamics::power_balance(const State& s, double A, Evaluation& e) {
  // σ_xy γ̇ A = D_H − P_P, D_H = Ṽ·R·Ṽ − 2γ̇ Ṽ·(R_FE:Ê) + γ̇² Ê:R_SE:Ê (solvent excluded).
  const Particles& p = s.particles;
  const int owned = p.owned();
  std::vector<double>& RV = product_;
  solver_.multiply(e.V, RV);
  // Friction torques use the lever arms a_i, a_j (model.md §4) while the force moment uses
  // the centre distance a_i + a_j + h: the identity then misses (γ̇/2) Σ h n × F^t.
  double lever = 0;
  for (const ContactRecord& c : e.forces.contacts) {
    if (!counted_here(p, s.pairs.pairs()[c.pair])) continue;
    const PairGeometry& g = e.forces.geometry[c.pair];
    lever += 0.5 * e.rate * g.h * cross(g.n, c.Ft);
  }
  const ImplicitSpringSums springs = implicit_spring_sums(p, s.pairs, e.forces, spring_dt(), e.V, e.rate);
  double terms[4] = {dot(e.V, RV, 3 * owned) - 2 * e.rate * dot(e.V, e.rhs_E, 3 * owned),
                     strain_dissipation(e.stresslets) + springs.strain_dissipation,
                     interaction_power(p, s.pairs, e.forces, prm_, e.V, e.rate), lever + springs.lever};
  domain_.sum(terms, 4);
  e.dissipation = terms[0] + e.rate * e.rate * terms[1];
  e.interaction_power = terms[2];
  e.lever_arm_power = terms[3];
  const double lhs = e.stress.particle().y() * kStressUnit * e.rate * A;  // in code units
  const double rhs = e.dissipation - e.interaction_power + e.lever_arm_power;
  const double scale = std::max({std::abs(lhs), std::abs(e.dissipation), std::abs(e.interaction_power), 1e-300});
  e.power_residual = (lhs - rhs) / scale;
}

const Evaluation& Dynamics::begin_step(State& s) {
  bool changed;
  {
    StageScope stage(Stage::pairs);
    changed = domain_.any(s.pairs.needs_rebuild(s.box, s.particles));
    // The warm starts travel with their particles when the decomposition migrates them.
    if (changed) domain_.rebuild(s, {&e0_.VE, &e0_.VP, &e0_.V, &e1_.VE, &e1_.VP, &e1_.V});
  }
  evaluate(s, changed, true, e0_);
  return e0_;
}

const char* to_string(StepRule r) {
  static const char* names[kStepRules] = {"displacement", "gap", "strain", "dt_max", "stability"};
  return names[static_cast<int>(r)];
}

StepChoice Dynamics::choose_step(const State& s, const Evaluation& e) const {
  const Particles& p = s.particles;
  double v[2] = {0, max_gap_rate(s.pairs, e.forces, e.V, e.rate, prm_.h_cut)};  // particles, gaps
  for (int i = 0; i < p.owned(); ++i)
    v[0] = std::max({v[0], p.U[i].norm(), p.radius[i] * std::abs(p.W[i])});
  domain_.max(v, 2);
  StepChoice c{largest_step(prm_), StepRule::dt_max};
  const auto bound = [&c](double dt, StepRule rule) {
    if (dt < c.dt) c = {dt, rule};
  };
  if (v[0] > 0) bound(prm_.disp_max / v[0], StepRule::displacement);
  if (v[1] > 0) bound(prm_.disp_max / v[1], StepRule::gap);
  if (e.rate != 0) bound(prm_.dstrain_max / std::abs(e.rate), StepRule::strain);
  return c;
}

void Dynamics::spring_rates_per_pair(const State& s, const Evaluation& e, std::vector<Vec2>& rt,
                                     std::vector<Vec2>& rr) {
  spring_rates(s.particles, s.pairs, e.forces, e.V, e.rate, contact_rt_, contact_rr_);
  rt.assign(s.pairs.pairs().size(), Vec2::Zero());
  rr.assign(s.pairs.pairs().size(), Vec2::Zero());
  for (std::size_t c = 0; c < e.forces.contacts.size(); ++c) {
    rt[e.forces.contacts[c].pair] = contact_rt_[c];
    rr[e.forces.contacts[c].pair] = contact_rr_[c];
  }
}

namespace {

// Velocity of particle i in the lab frame, at its (unwrapped) position: Ũ + γ̇ y x̂.
Vec2 lab_velocity(const Particles& p, int i, double rate) {
  return p.U[i] + Box::affine_velocity(p.pos[i], rate);
}

}  // namespace

void Dynamics::euler_move(const State& from, State& to, double dt) const {
  const Particles& p = from.particles;
  for (int i = 0; i < p.owned(); ++i) {
    to.particles.pos[i] = p.pos[i] + dt * lab_velocity(p, i, e0_.rate);
    to.particles.psi[i] = p.psi[i] + dt * (p.W[i] + affine_omega(e0_.rate));
  }
  domain_.refresh_ghosts(to.particles);
  const auto& fp = from.pairs.pairs();
  auto& tp = to.pairs.pairs();
  for (std::size_t k = 0; k < fp.size(); ++k) {
    tp[k].springs.xi_t = fp[k].springs.xi_t + dt * rt0_[k];
    tp[k].springs.xi_r = fp[k].springs.xi_r + dt * rr0_[k];
  }
  to.box.strain = from.box.strain + dt * e0_.rate;
}

double Dynamics::predictor_change(const Particles& p, const Evaluation& a,
                                  const Evaluation& b) const {
  // Relative change of the velocities and of γ̇ from the start to the predictor. A stiff mode
  // stepped with dt beyond its relaxation time τ changes by ~dt/τ (at Heun's stability limit
  // its predictor velocity is the mirror image of the start one): halving dt halves it.
  double diff = 0, ref = 0;
  for (int i = 0; i < p.owned(); ++i) {
    const double a_i = p.radius[i];
    const Vec2 ua(a.V[3 * i], a.V[3 * i + 1]), ub(b.V[3 * i], b.V[3 * i + 1]);
    diff = std::max({diff, (ub - ua).norm(), a_i * std::abs(b.V[3 * i + 2] - a.V[3 * i + 2])});
    ref = std::max({ref, ua.norm(), a_i * std::abs(a.V[3 * i + 2])});
  }
  diff = domain_.max(diff);
  ref = domain_.max(ref);
  double change = ref > 0 ? diff / ref : 0;
  if (a.rate != 0) change = std::max(change, std::abs(b.rate - a.rate) / std::abs(a.rate));
  return change;
}

double Dynamics::finish_step(State& s, double strain_target) {
  StageScope stage(Stage::update);
  const StepChoice choice = choose_step(s, e0_);
  // With implicit springs a step much longer than the springs' dt would be unstable again
  // (docs/numerics.md): it grows from the last one by at most StabilityLimit's factor.
  const double implicit_cap = spring_dt() > 0 ? StabilityLimit::kGrowth * spring_dt() : HUGE_VAL;
  double dt = std::min({choice.dt, limit_.cap(), implicit_cap});
  rule_ = dt < choice.dt ? StepRule::stability : choice.rule;
  const double remaining = strain_target - s.box.strain;
  bool landing = e0_.rate > 0 && dt * e0_.rate >= remaining;
  if (landing) dt = remaining / e0_.rate;
  Particles& p = s.particles;
  const int n = p.owned();  // springs of every local pair advance identically on each rank holding them
  spring_rates_per_pair(s, e0_, rt0_, rr0_);
  rejections_ = 0;

  if (prm_.integrator == Integrator::euler) {
    euler_move(s, s, dt);
    for (int i = 0; i < n; ++i) s.pairs.add_displacement(i, dt * p.U[i]);
  } else {
    // Heun: predictor with the start rates, corrector with the mean of both.
    const State& q = heun_predictor(s, dt);
    // The strain advances by dt × the mean rate: rescale dt to end on the target (not after a
    // rejected predictor, whose shorter dt no longer reaches it).
    const double mean_rate = 0.5 * (e0_.rate + e1_.rate);
    landing = mean_rate > 0 && (dt * mean_rate >= remaining || (landing && rejections_ == 0));
    if (landing) dt = remaining / mean_rate;
    heun_corrector(s, q, dt);
  }
  if (landing) s.box.strain = strain_target;  // exactly, not to round-off
  for (int i = 0; i < n; ++i) s.box.wrap(p.pos[i]);
  domain_.refresh_ghosts(p);
  s.time += dt;
  ++s.step;
  last_dt_ = dt;
  return dt;
}

const State& Dynamics::heun_predictor(const State& s, double& dt) {
  // A predictor that reveals an unstable step halves dt and is redone (StabilityLimit).
  const Particles& p = s.particles;
  if (!pred_storage_) pred_storage_ = std::make_unique<State>(prm_);
  State& q = *pred_storage_;
  // The predictor's solves start from this step's start solutions (one dt away).
  e1_.VE = e0_.VE;
  e1_.VP = e0_.VP;
  e1_.V = e0_.V;
  // An unstable mode's change halves with dt. One that does not shrink is a discontinuity of the
  // model (a pair crossing h_cut, a contact forming) that both steps cross; one that drops ten
  // times or more is one that only the longer step crossed. Neither is an instability: the step
  // is accepted, the crossing at the longer step, and the limit forgets that rejection (else a
  // discontinuity approached step after step halves dt every time and the run never reaches it:
  // docs/numerics.md, "Time-step rule").
  constexpr double kTolerance = 0.5, kCrossed = 0.1;
  constexpr int kMaxHalvings = 20;
  double previous = HUGE_VAL;
  bool unstable = false, unstable_before = false;
  StabilityLimit before_rejection = limit_;  // the limit before the latest rejection
  const StepRule rule_at_start = rule_;
  // The predictor's solution enters the step with weight ½, and its solve error is far less
  // than the step's own error (docs/performance.md: 10 × -ksp_rtol moved γ(t) by 10⁻² of
  // the time-step error in a flowing state, with 15–30 % fewer factorisations).
  solver_.set_relative_tolerance(prm_.predictor_rtol, prm_.predictor_rtol > 0 ? 1 : kPredictorLooser);
  auto predict = [&] {
    q.box = s.box;
    q.particles = s.particles;
    q.pairs = s.pairs;
    euler_move(s, q, dt);
    evaluate(q, false, false, e1_);
    return predictor_change(p, e0_, e1_);
  };
  for (;;) {
    const double change = predict();
    const bool halved = previous < HUGE_VAL;
    const bool both_cross = halved && change > kTolerance && change > 0.75 * previous;
    const bool longer_crossed = halved && previous <= 2 * kTolerance && change < kCrossed * previous;
    if (both_cross || longer_crossed) {
      limit_ = before_rejection;
      unstable = unstable_before;
      if (longer_crossed) {
        dt *= 2;
        if (--rejections_ == 0) rule_ = rule_at_start;
        predict();
      }
      break;
    }
    if (change <= kTolerance || rejections_ == kMaxHalvings) break;
    before_rejection = limit_;
    unstable_before = unstable;
    unstable = true;
    previous = change;
    limit_.rejected(dt);
    dt *= 0.5;
    ++rejections_;
    rule_ = StepRule::stability;
  }
  solver_.set_relative_tolerance(0);
  limit_.accepted(dt, unstable);  // what the predictor learnt, before the landing
  return q;
}

void Dynamics::heun_corrector(State& s, const State& q, double dt) {
  Particles& p = s.particles;
  const int n = p.owned();
  auto& pairs = s.pairs.pairs();
  spring_rates_per_pair(q, e1_, rt1_, rr1_);
  const auto& qp = q.pairs.pairs();

  for (int i = 0; i < n; ++i) {
    const Vec2 v0 = lab_velocity(p, i, e0_.rate);
    const Vec2 v1 = lab_velocity(q.particles, i, e1_.rate);
    p.pos[i] += 0.5 * dt * (v0 + v1);
    p.psi[i] += 0.5 * dt * (p.W[i] + q.particles.W[i] + affine_omega(e0_.rate + e1_.rate));
    s.pairs.add_displacement(i, 0.5 * dt * (p.U[i] + q.particles.U[i]));
  }
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    // The predictor decides whether the contact still exists at the end of the step.
    pairs[k].contact = qp[k].contact;
    if (!qp[k].contact) {
      pairs[k].springs = ContactSprings{};
      continue;
    }
    if (spring_dt() > 0) {
      // Implicit springs: linearly implicit Euler with the start rates (whose solve held
      // dt k_t), which damps a stiff spring mode at once; the Heun mean would only halve it
      // per step, and its lag behind a driven spring would enter the stress.
      pairs[k].springs.xi_t += dt * rt0_[k];
      pairs[k].springs.xi_r += dt * rr0_[k];
      continue;
    }
    pairs[k].springs.xi_t += 0.5 * dt * (rt0_[k] + rt1_[k]);
    pairs[k].springs.xi_r += 0.5 * dt * (rr0_[k] + rr1_[k]);
  }
  s.box.strain += 0.5 * dt * (e0_.rate + e1_.rate);
  // Warm start the next step's solves from the predictor's.
  e0_.VE.swap(e1_.VE);
  e0_.VP.swap(e1_.VP);
}

DynamicsMemory Dynamics::memory() const {
  return {limit_.cap(), limit_.failed(), last_dt_, e0_.VE, e0_.VP, e0_.V, e1_.VE, e1_.VP, e1_.V};
}

void Dynamics::restore(const DynamicsMemory& m) {
  limit_.restore(m.dt_limit, m.dt_failed);
  last_dt_ = m.spring_dt;
  e0_.VE = m.start_VE;
  e0_.VP = m.start_VP;
  e0_.V = m.start_V;
  e1_.VE = m.predictor_VE;
  e1_.VP = m.predictor_VP;
  e1_.V = m.predictor_V;
}

}  // namespace thicken
