// The spatial decomposition under mpiexec -n 1, 2 and 4, with slabs and with the METIS cell
// partition: the pairs found in parallel are the serial pairs (across the Lees–Edwards
// boundary at a non-zero offset too), contact springs survive particles crossing subdomain,
// Lees–Edwards and x boundaries, and K steps of the decomposed dynamics reproduce the
// one-rank run to round-off.
#include "thicken/dynamics.hpp"
#include "thicken/packing.hpp"
#include "thicken/petsc_solver.hpp"
#include "thicken/spatial_domain.hpp"
#include "mpi_world.hpp"
#include <gtest/gtest.h>
#include <petscsys.h>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <map>
#include <set>

using namespace thicken;

using thicken_test::root;
using thicken_test::world_size;

namespace {

State packed(const Params& prm, int N, double phi, unsigned seed, double strain) {
  Params q = prm;
  q.N = N;
  q.phi = phi;
  q.seed = seed;
  const Packing pk = make_packing(packing_request(q));
  State s(prm);
  s.box = pk.box;
  s.box.strain = strain;
  s.particles = packed_particles(pk);
  for (Vec2& r : s.particles.pos) s.box.wrap(r);
  return s;
}

std::set<std::pair<std::int64_t, std::int64_t>> id_pairs(const State& s) {
  std::set<std::pair<std::int64_t, std::int64_t>> out;
  for (const Pair& q : s.pairs.pairs()) out.emplace(s.particles.id[q.i], s.particles.id[q.j]);
  return out;
}

}  // namespace

class Decomposition : public ::testing::TestWithParam<const char*> {
 protected:
  Params params() const {
    Params p;
    p.partition = GetParam();
    return p;
  }
};

TEST_P(Decomposition, ParallelPairsEqualSerialPairsAcrossLeesEdwards) {
  const Params prm = params();
  // Strain 0.37: a Lees–Edwards offset that is no multiple of anything in the box.
  const State whole = packed(prm, 300, 0.74, 3, 0.37);
  SpatialDomain domain(PETSC_COMM_WORLD, prm);
  State local(prm);
  domain.distribute(whole, local);
  domain.rebuild(local, {});
  EXPECT_EQ(domain.ghost_count(), local.particles.ghosts);
  if (world_size() > 1) {
    EXPECT_GT(local.particles.ghosts, 0);
  }
  // Every local pair has an owned particle; ghosts are copies of their owners.
  for (const Pair& q : local.pairs.pairs()) EXPECT_TRUE(q.i < local.particles.owned() || q.j < local.particles.owned());

  GatheredState g(prm);
  domain.gather(local, nullptr, 0.0, {}, g);
  if (!root()) return;
  ASSERT_EQ(g.state.particles.size(), 300);
  for (int i = 0; i < 300; ++i) EXPECT_EQ(g.state.particles.id[i], i);
  const auto brute = find_pairs_brute_force(whole.box, whole.particles.pos, whole.particles.radius,
                                            prm.h_cut + prm.pair_skin);
  std::set<std::pair<std::int64_t, std::int64_t>> serial;
  int across = 0;
  for (const auto& [i, j] : brute) {
    serial.emplace(i, j);
    across += whole.box.separation(whole.particles.pos[i], whole.particles.pos[j]).ky != 0;
  }
  EXPECT_GT(across, 5) << "the test needs pairs across the Lees–Edwards boundary";
  EXPECT_EQ(id_pairs(g.state), serial);
  EXPECT_EQ(g.state.pairs.pairs().size(), brute.size()) << "a pair counted twice or missed";
}

// A METIS partition (-partition metis, on 2 and 4 ranks) leaves the stop handler as it was:
// GKlib would reinstall it one-shot (held_signals.hpp), so that a second SIGTERM killed the run.
void keep_sigterm(int) {}
TEST_P(Decomposition, PartitioningLeavesTheSigtermHandlerAsItWas) {
  const Params prm = params();
  struct sigaction mine = {}, previous, after;
  mine.sa_handler = keep_sigterm;
  sigemptyset(&mine.sa_mask);
  sigaction(SIGTERM, &mine, &previous);
  SpatialDomain domain(PETSC_COMM_WORLD, prm);
  State local(prm);
  domain.distribute(packed(prm, 300, 0.74, 3, 0.0), local);
  sigaction(SIGTERM, &previous, &after);
  EXPECT_TRUE(after.sa_handler == keep_sigterm);
  EXPECT_EQ(after.sa_flags & (SA_RESETHAND | SA_NODEFER), 0) << std::hex << after.sa_flags;
}

// The decomposition counts what it sends: one ghost refresh of a field of 3 doubles per
// particle is one message to each rank that holds ghosts of this one's particles, of 24 bytes
// per ghost sent; a sum is one collective. Nothing is sent on one rank.
TEST_P(Decomposition, CountsTheMessagesAndBytesItSends) {
  const Params prm = params();
  SpatialDomain domain(PETSC_COMM_WORLD, prm);
  State local(prm);
  domain.distribute(packed(prm, 300, 0.74, 3, 0.0), local);
  domain.rebuild(local, {});
  domain.reset_comm_stats();
  std::vector<double> field(3 * static_cast<std::size_t>(local.particles.size()), 1.0);
  domain.refresh_field(field);
  domain.sum(1.0);
  const Domain::CommStats c = domain.comm_stats();
  EXPECT_EQ(c.collectives, 1);
  // Every ghost a rank holds was sent once by its owner: the sums over ranks agree.
  const double ghosts = domain.sum(double(local.particles.ghosts)), bytes = domain.sum(c.bytes);
  EXPECT_DOUBLE_EQ(bytes, 24.0 * ghosts);
  if (world_size() == 1) {
    EXPECT_EQ(c.messages, 0);
    EXPECT_EQ(ghosts, 0);
  } else {
    EXPECT_GE(c.messages, 1);
    EXPECT_LE(c.messages, world_size() - 1);
    EXPECT_GT(ghosts, 0);
  }
}

TEST_P(Decomposition, SpringsFollowParticlesAcrossEveryBoundary) {
  const Params prm = params();
  const State whole = packed(prm, 300, 0.74, 5, 0.21);
  SpatialDomain domain(PETSC_COMM_WORLD, prm);
  State local(prm);
  domain.distribute(whole, local);
  domain.rebuild(local, {});
  // Give every pair springs that encode its ids; both ranks holding a pair set the same.
  auto springs_of = [](std::int64_t a, std::int64_t b) {
    ContactSprings sp;
    sp.xi_t = Vec2(1e-3 * a + 1e-6 * b, -1e-3 * b);
    sp.xi_r = Vec2(2e-4 * a, 3e-4 * b + 1e-7 * a);
    return sp;
  };
  Particles& p = local.particles;
  for (Pair& q : local.pairs.pairs()) {
    q.contact = true;
    q.springs = springs_of(p.id[q.i], p.id[q.j]);
  }
  const auto before = [&] {
    GatheredState g(prm);
    domain.gather(local, nullptr, 0.0, {}, g);
    return id_pairs(g.state);
  }();
  // A uniform translation keeps every nearest-image separation: the same pairs must come
  // back, with their springs, after the particles crossed slab boundaries (0.6 of a slab
  // up), the Lees–Edwards boundary (those wrapping through y = L_y) and x = L_x.
  const Vec2 shift(0.3 * whole.box.Lx, 0.6 * whole.box.Ly / world_size());
  int crossed_le = 0;
  for (int i = 0; i < p.owned(); ++i) {
    p.pos[i] += shift;
    crossed_le += local.box.wrap(p.pos[i]) != 0;
  }
  domain.refresh_ghosts(p);
  domain.rebuild(local, {});
  EXPECT_GT(domain.sum(crossed_le), 5);
  GatheredState g(prm);
  domain.gather(local, nullptr, 0.0, {}, g);
  if (!root()) return;
  EXPECT_EQ(id_pairs(g.state), before);
  int checked = 0;
  for (const Pair& q : g.state.pairs.pairs()) {
    const ContactSprings want = springs_of(g.state.particles.id[q.i], g.state.particles.id[q.j]);
    ASSERT_TRUE(q.contact);
    EXPECT_EQ(q.springs.xi_t, want.xi_t);
    EXPECT_EQ(q.springs.xi_r, want.xi_r);
    ++checked;
  }
  EXPECT_GT(checked, 500);
}

TEST_P(Decomposition, StepsEqualTheOneRankRunToRoundOff) {
  Params prm = params();
  prm.mu_r = 0.3;
  prm.stress = 60 * kPi;  // σ a_s = 10 F0: frictional contacts
  // Larger steps and a thin skin: rebuilds and migrations within a few dozen steps.
  prm.disp_max = 4e-3;
  prm.pair_skin = 0.05;
  const State whole = packed(prm, 300, 0.74, 7, 0.0);

  // The reference: the same state on one rank (every rank computes it alone).
  PetscResistanceSolver serial_solver(PETSC_COMM_SELF, prm.pc_lag);
  Dynamics serial_dyn(prm, serial_solver);
  State ref = whole;
  serial_dyn.begin_step(ref);

  PetscResistanceSolver solver(PETSC_COMM_WORLD, prm.pc_lag);
  SpatialDomain domain(PETSC_COMM_WORLD, prm);
  Dynamics dyn(prm, solver, domain);
  State s(prm);
  domain.distribute(whole, s);
  dyn.begin_step(s);

  constexpr int kSteps = 60;
  for (int k = 0; k < kSteps; ++k) {
    serial_dyn.finish_step(ref);
    const Evaluation& er = serial_dyn.begin_step(ref);
    dyn.finish_step(s);
    const Evaluation& e = dyn.begin_step(s);
    // Global quantities agree on every rank at every step.
    EXPECT_NEAR(e.rate, er.rate, 1e-10 * std::abs(er.rate)) << "step " << k;
    EXPECT_NEAR(e.stress.total_xy(), er.stress.total_xy(), 1e-9 * std::abs(er.stress.total_xy()));
    EXPECT_NEAR(e.stress.pressure(), er.stress.pressure(), 1e-8 * std::abs(er.stress.pressure()));
    EXPECT_LT(std::abs(e.power_residual), 1e-9);
  }
  EXPECT_NEAR(s.box.strain, ref.box.strain, 1e-10 * ref.box.strain);
  EXPECT_EQ(s.step, ref.step);
  EXPECT_GT(s.pairs.rebuilds(), 3) << "the test should cover pair-list rebuilds";
  // Four subdomains have boundaries enough for particles to migrate within these steps.
  if (world_size() == 4) {
    EXPECT_GT(domain.sum(domain.migrated()), 0) << "and migrations";
  }

  GatheredState g(prm);
  const Evaluation& e = dyn.begin_step(s);
  domain.gather(s, &e.forces.contacts, e.rate, {}, g);
  if (!root()) return;
  const Particles& gp = g.state.particles;
  const Particles& rp = ref.particles;
  ASSERT_EQ(gp.size(), rp.size());
  double dpos = 0, du = 0, umax = 0;
  for (int i = 0; i < rp.size(); ++i) {
    ASSERT_EQ(gp.id[i], rp.id[i]);
    dpos = std::max(dpos, ref.box.separation(rp.pos[i], gp.pos[i]).d.norm());
    du = std::max({du, (gp.U[i] - rp.U[i]).norm(), std::abs(gp.W[i] - rp.W[i])});
    umax = std::max(umax, rp.U[i].norm());
  }
  // Round-off of different summation orders and factorisations (MUMPS vs PETSc's
  // Cholesky), grown over 60 steps: stated tolerances, far below a wrong term.
  std::printf("  %s, %d ranks vs 1 after %d steps: |dR| %.2e, |dU| %.2e (max |U| %.2e), rate %.17g vs %.17g\n",
              GetParam(), world_size(), kSteps, dpos, du, umax, e.rate, ref.box.strain > 0 ? serial_dyn.begin_step(ref).rate : 0.0);
  EXPECT_LT(dpos, 1e-10);
  EXPECT_LT(du, 1e-9 * umax);
  std::map<std::pair<std::int64_t, std::int64_t>, ContactSprings> springs;
  for (const Pair& q : ref.pairs.pairs())
    if (q.contact) springs[{rp.id[q.i], rp.id[q.j]}] = q.springs;
  int contacts = 0;
  for (const Pair& q : g.state.pairs.pairs()) {
    if (!q.contact) continue;
    ++contacts;
    const auto it = springs.find({gp.id[q.i], gp.id[q.j]});
    ASSERT_NE(it, springs.end());
    EXPECT_LT((it->second.xi_t - q.springs.xi_t).norm(), 1e-10);
    EXPECT_LT((it->second.xi_r - q.springs.xi_r).norm(), 1e-10);
  }
  EXPECT_EQ(contacts, static_cast<int>(springs.size()));
  EXPECT_GT(contacts, 10);
}

INSTANTIATE_TEST_SUITE_P(Partitions, Decomposition, ::testing::Values("slabs", "metis"));

// N = 20: L_y ≈ 11 holds 3 slabs of the pair reach 2·1.4 + 0.5, so -n 4 must be refused
// with -partition slabs; the default (auto) then partitions 9 cells with METIS instead.
TEST(DecompositionLimits, TooManyRanksForSlabsIsAClearErrorAndAutoFallsBackToCells) {
  Params prm;
  prm.partition = "slabs";
  State whole = packed(prm, 20, 0.74, 1, 0.0);
  const int most = static_cast<int>(whole.box.Ly / (2 * prm.a_large + prm.h_cut + prm.pair_skin));
  ASSERT_EQ(most, 3);
  SpatialDomain slabs(PETSC_COMM_WORLD, prm);
  State local(prm);
  if (world_size() <= most) {
    EXPECT_NO_THROW(slabs.distribute(whole, local));
    EXPECT_FALSE(slabs.uses_cells());
  } else {
    try {
      slabs.distribute(whole, local);
      ADD_FAILURE() << "no error for " << world_size() << " ranks";
    } catch (const DomainError& e) {
      EXPECT_NE(std::string(e.what()).find("too many MPI ranks"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("at most 3 ranks"), std::string::npos) << e.what();
    }
  }
  prm.partition = "auto";
  SpatialDomain automatic(PETSC_COMM_WORLD, prm);
  State other(prm);
  automatic.distribute(whole, other);
  EXPECT_EQ(automatic.uses_cells(), world_size() > most);
  EXPECT_EQ(static_cast<int>(automatic.sum(other.particles.owned())), 20);
}
