// The preconditioner's lag policy (src/solver/lag_policy.hpp) alone: when it refactorises for a
// fixed lag and adaptively, how the price of a factorisation enters, the probes of lagging
// after cycles that did not lag, a failed lagged solve, and that restoring its counts (as a
// checkpoint does) gives the decisions of the uninterrupted sequence.
#include "solver/lag_policy.hpp"
#include <gtest/gtest.h>
#include <vector>

namespace {

using thicken::LagCounts;
using thicken::LagPolicy;

// The solves since the last assembly (their CG iterations), then an assembly's end: whether
// the new matrix's solves reuse the factor.
bool assembly(LagPolicy& p, std::initializer_list<long> iterations) {
  for (long its : iterations) p.count_solve(its);
  return p.end_assembly();
}

// The decisions for a sequence of assemblies, the solves before the k-th (those of the
// assembly before it) taking 1 + extra[k] iterations each.
std::vector<bool> decisions(LagPolicy& p, const std::vector<long>& extra) {
  std::vector<bool> lagged;
  for (long e : extra) lagged.push_back(assembly(p, {1 + e, 1 + e}));
  return lagged;
}

// Assemblies whose two solves take 1 + per_age·age CG iterations each, age the assemblies since
// the factor in use was computed (the configuration drifts from the factored one): the
// decisions.
std::vector<bool> drifting(LagPolicy& p, int assemblies, long per_age) {
  std::vector<bool> lagged;
  long age = 0;
  for (int k = 0; k < assemblies; ++k) {
    const bool reuse = p.end_assembly();  // then the new matrix's solves
    age = reuse ? age + 1 : 0;
    p.count_solve(1 + per_age * age);
    p.count_solve(1 + per_age * age);
    lagged.push_back(reuse);
  }
  return lagged;
}

}  // namespace

TEST(LagPolicy, AFixedLagRefactorisesEveryLagAssemblies) {
  LagPolicy p(3, 0, [] { return 1e9; });
  EXPECT_FALSE(p.adaptive());
  std::vector<bool> lagged;
  for (int k = 0; k < 7; ++k) lagged.push_back(assembly(p, {5, 5}));
  // The first assembly of a pattern always factorises; then every third.
  EXPECT_EQ(lagged, (std::vector<bool>{false, true, true, false, true, true, false}));
  EXPECT_EQ(p.factorisations(), 3);
  EXPECT_TRUE(p.keeps_factored_matrix());
  // A new pattern factorises whatever the counts say.
  p.new_pattern();
  EXPECT_FALSE(assembly(p, {1}));
  LagPolicy every(1, 0, [] { return 0.0; });
  EXPECT_FALSE(every.keeps_factored_matrix());
  for (int k = 0; k < 4; ++k) EXPECT_FALSE(assembly(every, {9}));
  EXPECT_EQ(every.factorisations(), 4);
}

// Reuse while extra·L < factor cost + the cycle's extra iterations so far + extra. Here each
// of an assembly's two solves takes 1 + age CG iterations, age the assemblies since the factor
// was computed, and a factorisation is worth 10 iterations: a cycle is the factorisation and 3
// lagged assemblies (extra 2, 4, 6: 2·2 < 10 + 0 + 2, 4·3 < 10 + 2 + 4, but 6·4 ≥ 10 + 6 + 6).
TEST(LagPolicy, TheAdaptiveLagWeighsExtraIterationsAgainstTheFactorisationsPrice) {
  LagPolicy p(0, 10, [] { return 1e9; });  // a given price: the default is not asked
  EXPECT_TRUE(p.adaptive());
  EXPECT_EQ(p.factor_cost(), 10);
  EXPECT_EQ(drifting(p, 9, 1), (std::vector<bool>{false, true, true, true, false, true, true, true, false}));
  EXPECT_EQ(p.factorisations(), 3);
}

// The price decides: negligible, it refactorises at every assembly but the probes; huge, never.
TEST(LagPolicy, ThePriceOfAFactorisationDecides) {
  LagPolicy cheap(0, 1e-9, [] { return 0.0; }), dear(0, 1e9, [] { return 0.0; });
  const std::vector<bool> c = drifting(cheap, 40, 3);
  drifting(dear, 40, 3);
  EXPECT_EQ(dear.factorisations(), 1);
  // Cheap: the second assembly tries a lagged factor (no cycle has tried one yet), which does not
  // pay; the next try waits 16 factorised cycles (assembly 20), the one after 32.
  std::vector<bool> expected(40, false);
  expected[1] = expected[19] = true;
  EXPECT_EQ(c, expected);
  EXPECT_EQ(cheap.factorisations(), 40 - 2);
  EXPECT_EQ(cheap.counts().probe_interval, 4 * LagPolicy::kProbeCycles);
}

// Without a given price the policy asks for the default each time (it follows the factor in
// use), and the defaults are the measured floors and slopes.
TEST(LagPolicy, TheDefaultPriceFollowsTheFactorisation) {
  double price = 14;
  LagPolicy p(0, 0, [&] { return price; });
  EXPECT_EQ(p.factor_cost(), 14);
  price = 5;
  EXPECT_EQ(p.factor_cost(), 5);
  EXPECT_EQ(LagPolicy::default_factor_cost(true, true, 1000), 5);   // MUMPS
  EXPECT_EQ(LagPolicy::default_factor_cost(false, false, 10), 14);  // the floor
  EXPECT_DOUBLE_EQ(LagPolicy::default_factor_cost(false, false, 100), 28);
  EXPECT_EQ(LagPolicy::default_factor_cost(false, true, 10), 20);
  EXPECT_DOUBLE_EQ(LagPolicy::default_factor_cost(false, true, 100), 40);
}

// A lagged solve that failed was refactorised: the cycle restarts at that assembly.
TEST(LagPolicy, AFailedLaggedSolveRestartsTheCycle) {
  LagPolicy p(4, 0, [] { return 0.0; });
  EXPECT_FALSE(assembly(p, {1}));
  EXPECT_TRUE(assembly(p, {3}));
  EXPECT_TRUE(p.lagged());
  p.refactorised();
  EXPECT_FALSE(p.lagged());
  EXPECT_EQ(p.factorisations(), 2);
  EXPECT_EQ(p.counts().since_factor, 1);
  // The next three reuse the new factor, the fourth refactorises.
  EXPECT_TRUE(assembly(p, {1}));
  EXPECT_TRUE(assembly(p, {1}));
  EXPECT_TRUE(assembly(p, {1}));
  EXPECT_FALSE(assembly(p, {1}));
}

// Restoring the counts in the middle of a cycle (a restart from a checkpoint, which
// refactorises the saved matrix) continues with the decisions of the uninterrupted policy.
TEST(LagPolicy, RestoredCountsRepeatTheDecisions) {
  std::vector<long> extra;
  for (int k = 0; k < 60; ++k) extra.push_back((k * 7) % 5);
  for (int split : {3, 10, 17, 31}) {
    LagPolicy whole(0, 6, [] { return 0.0; }), first(0, 6, [] { return 0.0; });
    const std::vector<bool> all = decisions(whole, extra);
    decisions(first, std::vector<long>(extra.begin(), extra.begin() + split));
    const LagCounts saved = first.counts();
    LagPolicy restarted(0, 6, [] { return 0.0; });
    restarted.restore(saved, first.reuse_next());  // the factor is recomputed when it is reused next
    const std::vector<bool> rest = decisions(restarted, std::vector<long>(extra.begin() + split, extra.end()));
    EXPECT_EQ(rest, std::vector<bool>(all.begin() + split, all.end())) << "split at " << split;
  }
  // Without a factor to restore, the next assembly factorises (a pattern without a factor yet).
  LagPolicy p(3, 0, [] { return 0.0; });
  LagCounts c;
  c.since_factor = 1;
  p.restore(c, false);
  EXPECT_FALSE(p.reuse_next());
  p.restore(c, true);
  EXPECT_TRUE(p.reuse_next());
}
