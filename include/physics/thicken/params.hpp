// Every run parameter with its default (model.md), in code units (a_s = F0 = t0 = 1), except
// stresses, which are in σ0 = F0/(6π a_s) (types.hpp, kStressUnit).
// A plain value type: io/options fills it from the PETSc options database and validates it.
#pragma once
#include "thicken/contact.hpp"
#include "thicken/lubrication.hpp"
#include "thicken/repulsion.hpp"
#include "thicken/texture.hpp"
#include <string>

namespace thicken {

enum class Integrator { heun, euler };
enum class Control { stress, rate };

struct Params {
  // System
  int N = 400;
  double phi = 0.76;
  double a_small = 1.0, a_large = 1.4;
  double large_fraction = 0.5;
  std::string mixture = "number";  // number | area
  double aspect = 1.0;             // L_y / L_x
  unsigned seed = 1;
  std::string init;                // packing file (run file of `pack`, or text); empty: pack

  // Driving (model.md §7): imposed σ̃ = σ/σ0 (stress control) or imposed γ̇̃ (rate control)
  Control control = Control::stress;
  double stress = 10.0;
  double shear_rate = 0.0;

  // Interactions (model.md §3–6)
  double h_r = 0.005, h_cut = 0.3, h_min = 1e-5, lambda_D = 0.05;
  double kn = 0.0;                 // 0: default_kn(σ̃)
  double mu_s = 1.0, mu_r = 0.0;
  Texture mu_r_texture = Texture::none, mu_s_texture = Texture::none;
  double texture_peak = 1.0;       // μ_peak of the sin4 texture
  FrictionRule friction_rule = FrictionRule::min;

  // Time stepping (model.md §8)
  Integrator integrator = Integrator::heun;
  double strain = 12.0;
  double disp_max = 1e-3;          // max non-affine displacement / gap change per step (a_s)
  double dstrain_max = 1e-3;       // max strain increment per step
  double pair_skin = 0.1;          // pair list range beyond h_cut (fastest measured, docs/performance.md)
  double dt_max = 0.0;             // upper bound on dt (t0), for nearly arrested states; 0: default_dt_max(σ̃)
  double jam_viscosity = 1e6;      // σ̃/|γ̇̃| above this ...
  int jam_steps = 200;             // ... for this many consecutive steps: shear jammed
  int jam_stall_steps = 100000;    // or a strain advance below kStallStrain in this many steps (0: never)
  int pc_lag = 0;                  // refactorise every pc_lag assemblies; 0: adaptive
  double pc_lag_factor_cost = 0;   // adaptive lag: a factorisation's cost in CG iterations (0: per solver)
  double predictor_rtol = 0;       // relative tolerance of the Heun predictor's solves (0: 10 × -ksp_rtol)
  double overlap_max = 50;         // a contact overlap δ_n beyond this many h_r is a numerical fault

  // Parallel decomposition (spatial_domain.hpp)
  double balance_tolerance = 0.1;  // recut the slabs when max/mean owned particles exceeds 1 + this
  // explicit | implicit: the sliding and rolling springs integrated explicitly, or linearly
  // implicitly (docs/numerics.md, "Implicit contact springs").
  std::string contact_springs = "explicit";
  std::string partition = "auto";  // slabs | metis | auto (slabs unless thinner than the pair reach)

  // Output
  std::string output = "thicken_run";
  bool force = false;
  double snapshot_every = 0.5;     // strain between snapshots
  int timeseries_every = 1;        // record every k-th step
  double steady_from = 2.0;
  double progress_every = 0.05;    // fraction of the strain between progress lines
  double checkpoint_every_strain = 0.5;   // strain between checkpoints (0: none by strain)
  double checkpoint_every_minutes = 30;   // wall-clock minutes between checkpoints (0: none)
  std::string restart;             // checkpoint to continue from (`thicken run -restart`)

  ContactParams contact() const { return {h_r, h_min, kn}; }
  LubricationParams lubrication() const { return {h_cut, h_min}; }
  RepulsionParams repulsion() const { return {1.0, lambda_D, h_cut, h_min}; }
};

// The force scale of an imposed stress σ̃ (σ0): the larger of the repulsion F0 and σ a_s,
// in F0. Contact forces scale with it (docs/numerics.md, "Defaults that follow the stress").
double contact_force_scale(double stress);
// Default Hertz stiffness: k_n ∝ the force scale keeps δ_n = (F/k_n)^{2/3} the same fraction
// of h_r at every stress.
double default_kn(double stress);
// Default largest step (t0): ∝ 1/k_n, the same fraction of a contact's relaxation time at every
// stress.
double default_dt_max(double stress);
// The stress that sets these defaults: the imposed σ̃, or under rate control a typical dense
// suspension's σ̃ = η_r γ̇̃ with η_r = 50·6π.
double defaults_stress(const Params& p);
// -dt_max, or its default where it is 0.
double largest_step(const Params& p);
// A stress-controlled run whose strain advances less than this in jam_stall_steps steps is
// arrested, and stops as shear jammed: its time step has collapsed (dt set by the stability
// bound near jamming), so it would run for ever without reaching a strain a flowing run does.
inline constexpr double kStallStrain = 1e-6;
// The shear rate below which a step counts towards shear jamming: σ̃/jam_viscosity.
double jam_rate(const Params& p);

}  // namespace thicken
