#include "lag_policy.hpp"
#include <algorithm>
#include <utility>

namespace thicken {

LagPolicy::LagPolicy(int lag, double factor_cost, std::function<double()> default_cost)
    : lag_(lag < 0 ? 0 : lag),
      factor_cost_(factor_cost),
      cost_given_(factor_cost > 0),
      default_cost_(std::move(default_cost)) {}

double LagPolicy::default_factor_cost(bool mumps, bool single_precision_passes, double work) {
  if (mumps) return kMumpsFactorCost;
  return single_precision_passes ? std::max(kSingleFactorCost, kSingleCostPerWork * work)
                                 : std::max(kFactorCost, kCostPerWork * work);
}

long LagPolicy::extra_iterations() const { return std::max(0L, counts_.assembly_iterations - counts_.assembly_solves); }

bool LagPolicy::reuse_next() const {
  if (unfactored_) return false;
  if (lag_ > 0) return counts_.since_factor % lag_ != 0;
  // Adaptive: the cost of a cycle of L assemblies on one factor is the factorisation (worth
  // factor_cost CG iterations) plus the extra iterations of its lagged solves, which grow as
  // the configuration drifts from the factored one. The mean cost per assembly falls as long as
  // the last assembly's extra iterations stay below it: reuse while extra·L < cycle cost.
  // Right after a factorisation, the first lagged assembly of the last cycle that tried one
  // predicts whether lagging pays at all (with MUMPS across ranks it often does not); it is
  // tried again after probe_interval cycles (8, doubled after each try that did not pay).
  if (counts_.since_factor == 1)
    return counts_.first_lag_extra < factor_cost() || counts_.cycles_unlagged >= counts_.probe_interval;
  const long extra = extra_iterations();
  return extra * counts_.since_factor < factor_cost() + counts_.lag_iterations + extra;
}

bool LagPolicy::end_assembly() {
  const long extra = extra_iterations();
  if (counts_.since_factor == 2) {  // the last assembly was a cycle's first lagged one
    counts_.first_lag_extra = extra;
    // A try that did not pay waits twice as long for the next (with MUMPS across ranks each
    // costs several slow triangular solves); one that paid resets the wait.
    counts_.probe_interval =
        extra < factor_cost() ? kProbeCycles : std::min(2 * counts_.probe_interval, kMaxProbeCycles);
  }
  lagged_ = reuse_next();
  if (counts_.since_factor == 1) counts_.cycles_unlagged = lagged_ ? 0 : counts_.cycles_unlagged + 1;
  counts_.lag_iterations = lagged_ ? counts_.lag_iterations + extra : 0;
  if (!lagged_) {
    counts_.since_factor = 0;
    ++factorisations_;
  }
  counts_.assembly_iterations = counts_.assembly_solves = 0;
  unfactored_ = false;
  ++counts_.since_factor;
  return lagged_;
}

void LagPolicy::refactorised() {
  lagged_ = false;
  counts_.since_factor = 1;
  counts_.lag_iterations = 0;
  ++factorisations_;
}

}  // namespace thicken
