// One time step of the overdamped dynamics (model.md §7–8): solve the resistance problem at
// the current configuration, set γ̇ from the imposed stress (or take the imposed rate), and
// advance positions, orientations, strain and contact springs with Heun or Euler.
#pragma once
#include "thicken/domain.hpp"
#include "thicken/interactions.hpp"
#include "thicken/state.hpp"
#include <algorithm>
#include <cmath>
#include <memory>

namespace thicken {

// The stress split into its parts (model.md §7), per unit area, in the stress unit σ0
// (types.hpp, kStressUnit).
struct StressParts {
  double solvent_xy = 0;                     // η0 ℓ_z γ̇ = γ̇ t0 σ0
  Stress3 hydrodynamic = Stress3::Zero();    // stresslets (isolated + lubrication)
  Stress3 contact = Stress3::Zero();         // Σ sym(F ⊗ d) of normal + sliding forces
  Stress3 repulsion = Stress3::Zero();
  Stress3 particle() const { return hydrodynamic + contact + repulsion; }
  double total_xy() const { return solvent_xy + particle().y(); }
  // P = −(Σ_xx + Σ_yy)/2 of the particle stress
  double pressure() const { Stress3 s = particle(); return -0.5 * (s.x() + s.z()); }
};

// The solved state of one configuration.
struct Evaluation {
  ForceField forces;
  std::vector<double> rhs_E;
  StressletOperator stresslets;
  std::vector<double> VE, VP, V;  // Ṽ per unit γ̇, force-driven part, total
  double rate = 0;                // γ̇
  double eta_E = 0;               // η^E: dσ_xy/dγ̇ (solvent + hydrodynamic, per area; σ0 t0)
  double sigma_P = 0;             // σ^P_xy (per area; σ0)
  StressParts stress;
  SolveStats solve_E, solve_P;
  // Power identity of model.md §7, σ_xy γ̇ A = D_H − P_P (solvent excluded), relative to the
  // largest term. The friction lever-arm term (see dynamics.cpp) is accounted for, so the
  // residual is at solver precision; lever_arm_power shows its size.
  double power_residual = 0;
  double lever_arm_power = 0;
  double dissipation = 0;         // D_H
  double interaction_power = 0;   // P_P
};

// The stability limit of dt learnt from the Heun predictor (docs/numerics.md, "Stability
// control"). A rejected predictor at dt marks the instability; the step is redone at dt/2 and
// the limit then grows by 20 % per accepted step up to 0.8 of the dt that failed, and creeps
// on above it by 2 % per step, so that it follows a limit that moves up. An accepted step
// beyond the failed dt forgets it.
class StabilityLimit {
 public:
  static constexpr double kGrowth = 1.2, kBackoff = 0.8, kCreep = 1.02;
  double cap() const { return cap_; }
  double failed() const { return failed_; }
  void rejected(double dt) { failed_ = dt; }
  // After a step of dt; `redone`: after a rejection in this step.
  void accepted(double dt, bool redone) {
    if (redone) {
      cap_ = dt;
      return;
    }
    if (dt > failed_) failed_ = HUGE_VAL;
    const double target = kBackoff * failed_;
    cap_ = cap_ < target ? std::min(kGrowth * cap_, target) : kCreep * cap_;
  }
  void restore(double cap, double failed) { cap_ = cap, failed_ = failed; }

 private:
  double cap_ = HUGE_VAL, failed_ = HUGE_VAL;
};

// What the next steps depend on beyond the State, for checkpoints: the stability limit of
// dt and the solutions the next solves start from (3 per local particle, in particle order;
// empty before the first solve). `start_*` warm-start the next begin_step, `predictor_*` the next
// predictor (V is an initial guess only under rate control).
struct DynamicsMemory {
  double dt_limit = HUGE_VAL, dt_failed = HUGE_VAL;
  double spring_dt = 0;  // the dt of the implicit springs' next evaluations (the last step's)
  std::vector<double> start_VE, start_VP, start_V, predictor_VE, predictor_VP, predictor_V;

  // The checkpoint's /dynamics section through io (io/checkpoint.cpp); M is DynamicsMemory
  // or const DynamicsMemory.
  template <class Io, class M>
  static void checkpoint_section(Io& io, M& m) {
    io.group("dynamics");
    io.number("dt_limit", m.dt_limit);
    io.number("dt_failed", m.dt_failed);
    io.optional_number("spring_dt", m.spring_dt);
    io.array("start_VE", m.start_VE, 3);
    io.array("start_VP", m.start_VP, 3);
    io.array("start_V", m.start_V, 3);
    io.array("predictor_VE", m.predictor_VE, 3);
    io.array("predictor_VP", m.predictor_VP, 3);
    io.array("predictor_V", m.predictor_V, 3);
  }
};

// The bound that set a step's dt (docs/numerics.md, "Time-step rule"): the largest non-affine
// particle displacement (|Ũ| or a|W̃|), the largest change of an interacting gap (|dh/dt|), the
// strain increment, dt_max, or the stability limit learnt from rejected predictors.
enum class StepRule { displacement = 0, gap = 1, strain = 2, dt_max = 3, stability = 4 };
constexpr int kStepRules = 5;
const char* to_string(StepRule r);

struct StepChoice {
  double dt;
  StepRule rule;
};

class Dynamics {
 public:
  // Without a domain the dynamics run on one rank (every particle owned).
  Dynamics(const Params& prm, ResistanceSolver& solver) : Dynamics(prm, solver, serial_) {}
  Dynamics(const Params& prm, ResistanceSolver& solver, Domain& domain)
      : prm_(prm), solver_(solver), domain_(domain), implicit_springs_(prm.contact_springs == "implicit") {}

  // Updates the pair list, solves at the current configuration, stores Ũ, W̃ in the
  // particles, and returns the evaluation (valid until the next call).
  const Evaluation& begin_step(State& s);
  // Chooses dt from the begin_step solution and advances the state by one step. A step that
  // would pass strain_target is shortened to end on it exactly (a run's last step; under
  // Heun dt is rescaled after the predictor, so that the step's mean rate lands it).
  double finish_step(State& s, double strain_target = HUGE_VAL);
  // Solves at a configuration (contacts formed/opened, springs capped) without stepping.
  void evaluate(State& s, bool pattern_changed, bool with_power, Evaluation& e);

  // dt from the displacement rule (docs/numerics.md), before the stability limit, and the
  // bound that set it.
  StepChoice choose_step(const State& s, const Evaluation& e) const;
  double choose_dt(const State& s, const Evaluation& e) const { return choose_step(s, e).dt; }
  // Predictor evaluations rejected as unstable in the last step (each halved dt).
  int rejections() const { return rejections_; }
  // The bound that set the last step's dt (stability when a predictor was rejected).
  StepRule step_rule() const { return rule_; }
  const Params& params() const { return prm_; }
  const Domain& domain() const { return domain_; }

  // Saved between finish_step and the next begin_step; restored before that begin_step, it
  // makes the continuation identical to the uninterrupted run.
  DynamicsMemory memory() const;
  void restore(const DynamicsMemory& m);

 private:
  const Params& prm_;
  ResistanceSolver& solver_;
  Domain serial_;
  Domain& domain_;
  const bool implicit_springs_;  // -contact_springs implicit
  Evaluation e0_, e1_;
  std::vector<Vec2> rt0_, rr0_, rt1_, rr1_;  // spring rates per pair at start and predictor
  std::vector<Vec2> contact_rt_, contact_rr_;  // the same per contact (scratch, kept to reuse its storage)
  std::vector<PairIndex> pattern_;           // the pairs' (i, j), the matrix pattern
  std::vector<double> product_;              // R_FU·Ṽ for the dissipation
  std::unique_ptr<State> pred_storage_;
  StabilityLimit limit_;  // learnt from rejected predictors
  double last_dt_ = 0;    // the last step's dt: the implicit springs' dt in the next one
  int rejections_ = 0;
  StepRule rule_ = StepRule::displacement;

  // The solves of an evaluation and the stresses that follow: under stress control the two
  // systems V^E, V^P and γ̇ from the stress balance, under rate control one system.
  void solve_at_stress(const State& s, double A, Evaluation& e);
  void solve_at_rate(const State& s, double A, int n, Evaluation& e);
  // The dt over which the springs are implicit in this step's evaluations (0: explicit).
  double spring_dt() const;
  // Heun's predictor from s with the start rates, halving dt while it reveals an unstable
  // step (StabilityLimit); the predicted state, valid until the next call.
  const State& heun_predictor(const State& s, double& dt);
  // s advanced by dt with the mean of the start and predictor rates.
  void heun_corrector(State& s, const State& q, double dt);
  // D_H, P_P and the residual of the power identity σ_xy γ̇ A = D_H − P_P.
  void power_balance(const State& s, double A, Evaluation& e);
  // `to` = `from` advanced by dt with the start rates (to may be from itself).
  void euler_move(const State& from, State& to, double dt) const;
  double predictor_change(const Particles& p, const Evaluation& a, const Evaluation& b) const;

  void spring_rates_per_pair(const State& s, const Evaluation& e, std::vector<Vec2>& rt,
                             std::vector<Vec2>& rr);
};

}  // namespace thicken
