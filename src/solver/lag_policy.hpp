// When the resistance solver refactorises its preconditioner: every `lag` assemblies (a fixed
// -thicken_pc_lag), or, with lag 0, adaptively, by comparing the extra CG iterations of the
// lagged solves with the price of a factorisation counted in CG iterations. The policy holds
// nothing but counts (LagCounts, which a checkpoint saves), so a restart that restores them
// makes the same decisions as the uninterrupted run.
#pragma once
#include "thicken/petsc_solver.hpp"
#include <functional>

namespace thicken {

class LagPolicy {
 public:
  // lag: refactorise every `lag` assemblies (1: every one), 0: adaptive. factor_cost > 0 is the
  // adaptive lag's price of a factorisation (-thicken_pc_lag_factor_cost); otherwise
  // default_cost() gives it, asked whenever it is needed (it depends on the factor in use).
  LagPolicy(int lag, double factor_cost, std::function<double()> default_cost);

  // The price of a factorisation by default, in CG iterations: a factorisation's time against
  // one CG iteration's (a pass over the factor and a product with R). MUMPS's triangular solves
  // are dear, so its factorisation is worth few iterations. A lower price for thicken's
  // Cholesky makes the rule stop lagging at sizes where lagging still pays. With the
  // single-precision passes an iteration costs less, so a factorisation is worth more of them.
  // The floors hold for small factors; a larger factor's price grows with its work per block w
  // (BlockCholesky::factor_work_per_block), since a factorisation's work grows faster with N
  // than a pass's. Floors and slopes are the fastest prices measured (docs/performance.md,
  // "The solver against the libraries" and "Measurements behind the code").
  static double default_factor_cost(bool mumps, bool single_precision_passes, double work_per_block);
  static constexpr double kFactorCost = 14, kMumpsFactorCost = 5, kSingleFactorCost = 20;
  static constexpr double kCostPerWork = 0.28, kSingleCostPerWork = 0.4;
  static constexpr long kProbeCycles = 8, kMaxProbeCycles = 128;

  bool adaptive() const { return lag_ == 0; }
  int lag() const { return lag_; }
  void set_lag(int lag) { lag_ = lag < 0 ? 0 : lag; }  // -ksp_type preonly: 1 (no Krylov correction)
  double factor_cost() const { return cost_given_ ? factor_cost_ : default_cost_(); }
  // Whether a factor's matrix must be kept (for a checkpoint to refactorise it): not when every
  // assembly refactorises.
  bool keeps_factored_matrix() const { return lag_ != 1; }

  // A new pattern: its first assembly factorises whatever the counts say.
  void new_pattern() { unfactored_ = true; }
  // CG iterations of one solve of the current assembly.
  void count_solve(long iterations) {
    counts_.assembly_iterations += iterations;
    ++counts_.assembly_solves;
  }
  // At the end of an assembly: true when its solves reuse the current factor, false when it is
  // factorised (counted in factorisations()).
  bool end_assembly();
  bool lagged() const { return lagged_; }
  // A lagged solve failed: the current assembly is factorised after all.
  void refactorised();
  // Whether the next assembly keeps the current factor.
  bool reuse_next() const;
  long factorisations() const { return factorisations_; }

  const LagCounts& counts() const { return counts_; }
  // The counts of a checkpoint; `factored`: the caller has just recomputed its factor (else the
  // next assembly factorises, if the pattern has no factor yet).
  void restore(const LagCounts& counts, bool factored) {
    counts_ = counts;
    if (factored) unfactored_ = false;
  }

 private:
  int lag_;
  double factor_cost_;
  bool cost_given_;
  std::function<double()> default_cost_;
  LagCounts counts_;
  long factorisations_ = 0;
  bool lagged_ = false;     // the current preconditioner is an older factor
  bool unfactored_ = true;  // no factor of the current pattern yet
  // CG iterations of the solves since the last assembly beyond one per solve.
  long extra_iterations() const;
};

}  // namespace thicken
