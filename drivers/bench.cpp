// `thicken bench`: times a fixed number of steps of a sheared state (after a warm-up strain
// that builds the contact network) and reports time per step and per unit strain, the stage
// split, KSP iterations and memory. docs/performance.md says how the tables are made.
#include "commands.hpp"
#include "thicken/dynamics.hpp"
#include "thicken/options.hpp"
#include "thicken/petsc_solver.hpp"
#include "thicken/stages.hpp"
#include <petscsys.h>
#include <sys/resource.h>
#include <cstdio>

namespace thicken {

namespace {

// CPU seconds of this process: less sensitive than wall time to other load on the machine.
double cpu_seconds() {
  struct rusage ru;
  getrusage(RUSAGE_SELF, &ru);
  return ru.ru_utime.tv_sec + ru.ru_stime.tv_sec + 1e-6 * (ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
}

struct BenchOptions {
  PetscInt steps = 50;
  PetscReal warmup_strain = 0.05;
};

BenchOptions read_bench_options() {
  BenchOptions b;
  PetscOptionsGetInt(nullptr, nullptr, "-bench_steps", &b.steps, nullptr);
  PetscOptionsGetReal(nullptr, nullptr, "-bench_warmup_strain", &b.warmup_strain, nullptr);
  if (b.steps < 1) throw OptionError("option -bench_steps must be >= 1");
  if (b.warmup_strain < 0) throw OptionError("option -bench_warmup_strain must be >= 0");
  return b;
}

}  // namespace

int command_bench() {
  const Params p = read_params();
  const BenchOptions b = read_bench_options();
  PetscResistanceSolver solver(PETSC_COMM_WORLD, p.pc_lag);
  if (help_requested()) {
    if (is_root())
      std::printf("  -bench_steps <%d>: steps timed\n  -bench_warmup_strain <%g>: strain sheared "
                  "before timing\n", static_cast<int>(b.steps), b.warmup_strain);
    return 0;
  }
  const int ranks = require_one_rank("bench");
  const Configuration c = initial_configuration(p);
  State s(p);
  s.box = c.box;
  s.particles = c.particles;
  Dynamics dyn(p, solver);
  dyn.begin_step(s);
  reject_unused_options();
  while (s.box.strain < b.warmup_strain) {
    dyn.finish_step(s);
    dyn.begin_step(s);
  }

  reset_stage_clock();
  long iterations = 0, solves = 0;
  const double strain0 = s.box.strain, t0 = wall_seconds(), c0 = cpu_seconds();
  for (PetscInt k = 0; k < b.steps; ++k) {
    dyn.finish_step(s);
    const Evaluation& e = dyn.begin_step(s);
    iterations += e.solve_E.iterations + e.solve_P.iterations;
    solves += p.control == Control::stress ? 2 : 1;
  }
  const double wall = wall_seconds() - t0, cpu = cpu_seconds() - c0, dstrain = s.box.strain - strain0;
  struct rusage ru;
  getrusage(RUSAGE_SELF, &ru);
  const double per_step = wall / b.steps;
  const double steps_per_strain = dstrain > 0 ? b.steps / dstrain : 0;
  if (is_root()) {
    std::printf("bench: N = %d, phi = %.4f, stress = %g, mu_r = %g, ranks = %d, steps = %d from strain %.4f, "
                "pairs = %zu, contacts = %zu\n",
                s.particles.size(), p.phi, p.stress, p.mu_r, ranks, static_cast<int>(b.steps), strain0,
                s.pairs.pairs().size(), dyn.begin_step(s).forces.contacts.size());
    std::printf("  time per step      %10.4f ms (CPU %.4f ms)\n", 1e3 * per_step, 1e3 * cpu / b.steps);
    std::printf("  steps per strain   %10.0f\n", steps_per_strain);
    std::printf("  time per strain    %10.2f s\n", per_step * steps_per_strain);
    std::printf("  KSP its per solve  %10.2f\n", solves ? double(iterations) / solves : 0.0);
    std::printf("  peak memory        %10.2f kB per particle (max RSS %.1f MB)\n",
                ru.ru_maxrss / double(s.particles.size()), ru.ru_maxrss / 1024.0);
    for (int k = 0; k < kStageCount; ++k)
      std::printf("  stage %-9s   %10.4f ms/step (%4.1f %%)\n", stage_name(static_cast<Stage>(k)),
                  1e3 * stage_seconds(static_cast<Stage>(k)) / b.steps,
                  100 * stage_seconds(static_cast<Stage>(k)) / wall);
    std::printf("BENCH N=%d ranks=%d ms_per_step=%.4f cpu_ms_per_step=%.4f steps_per_strain=%.1f "
                "s_per_strain=%.3f ksp_its=%.2f kB_per_particle=%.2f\n",
                s.particles.size(), ranks, 1e3 * per_step, 1e3 * cpu / b.steps, steps_per_strain,
                per_step * steps_per_strain,
                solves ? double(iterations) / solves : 0.0, ru.ru_maxrss / double(s.particles.size()));
  }
  return 0;
}

}  // namespace thicken
