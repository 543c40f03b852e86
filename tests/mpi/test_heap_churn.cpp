// No heap churn in the time step, on 1, 2 and 4 ranks. Every C++ allocation
// of this test binary is counted (a replacement operator new). Between pair-list rebuilds the
// evaluations, the solves, the ghost exchanges and the update reuse their storage, so the steps
// there may allocate only where a buffer grows past its largest size so far: far fewer than one
// allocation per step (a buffer made afresh in every step gives at least one). A rebuild (new
// pairs, ghosts, migration, ordering and matrix pattern) allocates, and so may the step after
// it, while the buffers sized by the pair count grow to the new list; so may a step with more
// contacts on a rank than it had before, while the buffers sized by the contact count grow.
#include "thicken/dynamics.hpp"
#include "thicken/packing.hpp"
#include "thicken/petsc_solver.hpp"
#include "thicken/spatial_domain.hpp"
#include "mpi_world.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <new>

namespace {
std::atomic<long> allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  ++allocations;
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

using namespace thicken;

TEST(HeapChurn, AStepBetweenPairListRebuildsAllocatesNothing) {
  Params prm;
  prm.control = Control::stress;
  prm.stress = 60 * kPi;  // σ a_s = 10 F0: frictional contacts
  prm.mu_s = 1.0;
  prm.mu_r = 0.3;
  prm.kn = default_kn(prm.stress);  // the driver's stiffness for this stress
  prm.N = 300;
  prm.phi = 0.76;
  prm.seed = 3;
  const Packing pk = make_packing(packing_request(prm));
  State whole(prm), s(prm);
  whole.box = pk.box;
  whole.particles = packed_particles(pk);
  PetscResistanceSolver solver(PETSC_COMM_WORLD, prm.pc_lag);
  SpatialDomain domain(PETSC_COMM_WORLD, prm);
  domain.distribute(whole, s);
  Dynamics dyn(prm, solver, domain);
  dyn.begin_step(s);
  for (int k = 0; k < 30; ++k) dyn.finish_step(s), dyn.begin_step(s);  // buffers at their working size
  int quiet_steps = 0, rebuild_steps = 0, growth_steps = 0;
  long quiet_allocations = 0;
  bool after_rebuild = true;
  std::size_t most_contacts = 0;
  for (int k = 0; k < 200; ++k) {
    const int rebuilds = s.pairs.rebuilds();  // the same on every rank: a rebuild is collective
    const long before = allocations.load();
    dyn.finish_step(s);
    const Evaluation& e = dyn.begin_step(s);
    const long made = allocations.load() - before;
    const bool rebuilt = s.pairs.rebuilds() != rebuilds;
    const bool more_contacts = e.forces.contacts.size() > most_contacts;
    most_contacts = std::max(most_contacts, e.forces.contacts.size());
    if (!rebuilt && !after_rebuild && !more_contacts) {
      ++quiet_steps;
      quiet_allocations += made;
    }
    rebuild_steps += rebuilt;
    growth_steps += more_contacts;
    after_rebuild = rebuilt;
  }
  std::printf("[measured] rank %d of %d: %d steps between rebuilds made %ld allocations; %d steps rebuilt "
              "the pair list, %d had more contacts than before (up to %zu)\n",
              thicken_test::world_rank(), thicken_test::world_size(), quiet_steps, quiet_allocations, rebuild_steps,
              growth_steps, most_contacts);
  EXPECT_GE(quiet_steps, 100) << "too few steps between rebuilds to say anything";
  EXPECT_LE(quiet_allocations, quiet_steps / 20) << "rank " << thicken_test::world_rank();
  EXPECT_GE(rebuild_steps, 1) << "the run should also exercise rebuilds";
}
