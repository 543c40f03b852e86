// The one place where the pair terms of model.md §3–6 are summed over the pair list:
// contact and repulsion forces F^P with their force moments, the resistance matrix and the
// strain forcing R_FE:Ê, the lubrication stresslets, and the contact spring rates.
#pragma once
#include "thicken/lubrication.hpp"
#include "thicken/pair_list.hpp"
#include "thicken/params.hpp"
#include "thicken/resistance_solver.hpp"

namespace thicken {

using Stress3 = Eigen::Vector3d;  // in-plane (xx, xy, yy)

// sym(F ⊗ d): the force moment of a pair, F the force on i, d = R_j − R_i.
inline Stress3 force_moment(const Vec2& F, const Vec2& d) {
  return Stress3(F.x() * d.x(), 0.5 * (F.x() * d.y() + F.y() * d.x()), F.y() * d.y());
}

// Everything that does not depend on velocities, for one configuration.
struct ForceField {
  std::vector<PairGeometry> geometry;  // one per pair of the list
  std::vector<double> FP;              // 3N: contact + repulsion forces and torques
  Stress3 contact_moment = Stress3::Zero();    // Σ sym(F ⊗ d), normal + sliding
  Stress3 repulsion_moment = Stress3::Zero();
  std::vector<ContactRecord> contacts;
};

// Friction coefficients of a contact with its textures and combination rule (model.md §5).
void contact_friction(const Params& prm, const Particles& p, int i, int j, const Vec2& n,
                      double* mu_s, double* mu_r);

// Evaluates geometry, forms/opens contacts (springs reset on opening), applies tangency and
// Coulomb caps to the stored springs, and sums F^P and the force moments.
void evaluate_forces(const Box& box, const Particles& p, PairList& list, const Params& prm,
                     ForceField& out);

// The hydrodynamic stresslet summed over the system as a linear function of (Ṽ, c), for one
// configuration: Σ_α S_α = −Σ_pairs R_SU·(Ṽ_i, Ṽ_j) + c (Σ_pairs R_SE + Σ_i S_iso,i), with R_SU
// and R_SE summed over the pair's two particles (model.md §3). Holds the pairs this rank counts.
struct StressletOperator {
  struct PairBlock {
    int i, j;
    PairStressletCoefficients R_SU;  // R_SU in compact form (lubrication.hpp)
  };
  std::vector<PairBlock> pairs;
  Stress3 strain = Stress3::Zero();  // the c-coefficient, isolated spheres included
  void clear() {
    pairs.clear();
    strain.setZero();
  }
};

// Assembles R_FU (drag + lubrication) into the solver, returns R_FE:Ê in rhs_E (3N) and the
// stresslet operator of the same pair blocks (one evaluation of the lubrication functions).
// spring_dt > 0: the sliding and rolling springs of the uncapped contacts linearly implicit
// over that step (docs/numerics.md, "Implicit contact springs"): dt k_t g gᵀ joins R_FU and
// −dt k_t v_E g the strain forcing, g mapping the pair's velocities to the spring's rate.
void assemble_resistance(const Particles& p, const PairList& list, const ForceField& f,
                         const Params& prm, ResistanceSolver& solver, std::vector<double>& rhs_E,
                         StressletOperator& S, double spring_dt = 0);

// What the implicit springs add to the sums over the system, for velocities V (3N, = Ṽ) and
// strain factor c, over the contacts this rank counts: the force moment Σ sym(ΔF^t ⊗ d) with
// ΔF^t = −dt k_t v t on i, v = g·V + c v_E the sliding rate; the strain part Σ dt k_t v_E² of
// the dissipation; and the lever-arm term (c/2) Σ h n × ΔF^t (as for F^t, dynamics.cpp).
struct ImplicitSpringSums {
  Stress3 moment = Stress3::Zero();
  double strain_dissipation = 0, lever = 0;
};
ImplicitSpringSums implicit_spring_sums(const Particles& p, const PairList& list, const ForceField& f,
                                        double spring_dt, const std::vector<double>& V, double c);

// The stresslet operator alone, as assemble_resistance returns it.
StressletOperator stresslet_operator(const Particles& p, const PairList& list, const ForceField& f,
                                     const Params& prm);

// Sums over the system (moments, stresslets, powers) take this rank's share: its owned
// particles and the pairs it counts (domain.hpp); F^P and R_FE:Ê are complete for owned
// particles, because every pair touching one is evaluated here.

// Hydrodynamic stresslet sum Σ_α S_α for velocities V (3N, = Ṽ) and strain factor c
// (S = −R_SU·V + R_SE·c, plus the isolated-sphere stresslets times c).
Stress3 hydrodynamic_stresslet(const StressletOperator& S, const std::vector<double>& V, double c);
Stress3 hydrodynamic_stresslet(const Particles& p, const PairList& list, const ForceField& f,
                               const Params& prm, const std::vector<double>& V, double c);

// E∞:R_SE:E∞ / γ̇² including the isolated spheres (the strain-strain dissipation).
inline double strain_dissipation(const StressletOperator& S) { return S.strain.y(); }

// Power of the contact, friction and repulsive forces on the particle motion,
// P_P = Σ_pairs [F_ij·(U_i − U_j') + T_ij Ω_i + T_ji Ω_j] with image velocities.
double interaction_power(const Particles& p, const PairList& list, const ForceField& f,
                         const Params& prm, const std::vector<double>& V, double rate);

// dξ^t/dt and dξ^r/dt for every contact record, for velocities V = Ṽ and shear rate γ̇.
void spring_rates(const Particles& p, const PairList& list, const ForceField& f,
                  const std::vector<double>& V, double rate, std::vector<Vec2>& dxi_t,
                  std::vector<Vec2>& dxi_r);

// Largest |dh/dt| over pairs within the lubrication range.
double max_gap_rate(const PairList& list, const ForceField& f, const std::vector<double>& V,
                    double rate, double h_cut);

}  // namespace thicken
