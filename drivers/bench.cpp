// `thicken bench`: times a fixed number of steps of a sheared state (after a warm-up strain
// that builds the contact network) and reports time per step and per unit strain, the stage
// split, KSP iterations and memory. docs/performance.md says how the tables are made.
#include "commands.hpp"
#include "thicken/dynamics.hpp"
#include "thicken/info.hpp"
#include "thicken/jamming.hpp"
#include "thicken/options.hpp"
#include "thicken/petsc_solver.hpp"
#include "thicken/spatial_domain.hpp"
#include "thicken/stages.hpp"
#include <petscsys.h>
#include <sys/resource.h>
#include <cstdio>
#include <string>
#include <vector>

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
  std::string scaling;  // "", strong or weak
};

BenchOptions read_bench_options() {
  BenchOptions b;
  PetscOptionsGetInt(nullptr, nullptr, "-bench_steps", &b.steps, nullptr);
  PetscOptionsGetReal(nullptr, nullptr, "-bench_warmup_strain", &b.warmup_strain, nullptr);
  char mode[16] = "";
  PetscBool set = PETSC_FALSE;
  PetscOptionsGetString(nullptr, nullptr, "-bench_scaling", mode, sizeof mode, &set);
  b.scaling = mode;
  if (b.steps < 1) throw OptionError("option -bench_steps must be >= 1");
  if (b.warmup_strain < 0) throw OptionError("option -bench_warmup_strain must be >= 0");
  if (set && b.scaling != "strong" && b.scaling != "weak")
    throw OptionError("option -bench_scaling must be strong or weak, not '" + b.scaling + "'");
  return b;
}

struct BenchResult {
  int N = 0, ranks = 1;
  double per_step = 0, cpu_per_step = 0, steps_per_strain = 0, its_per_solve = 0, kb_per_particle = 0;
  double its_E = 0, its_P = 0;  // per step's start evaluation: V^E's and V^P's CG iterations
  double stage[kStageCount] = {0};  // seconds per step
  std::size_t pairs = 0, contacts = 0;
  std::string solver;  // PetscResistanceSolver::description()
  long supernode_rows = 0, supernode_root = 0;  // all ranks' block rows in supernodes, and -pc_thicken_supernode_rows
  long factor_blocks = 0, single_blocks = -1;  // blocks of L in thicken's Cholesky (all ranks), -pc_thicken_single_precision_blocks
  int single_ranks = 0;                           // ranks whose lagged passes read L in single precision
  double factor_cost = 0, factor_work = 0;        // the adaptive lag's price of a factorisation, and its basis
  PetscResistanceSolver::SeparatorFronts separator;  // across ranks: its tree's fronts
  long max_separator = 0;                            // the limit on the largest front
  double rule_fraction[kStepRules] = {};  // the timed steps whose dt each rule set
  double rejections_per_step = 0;         // predictors redone with a halved dt
  // Per rank and step: compute (every stage but Comm and IO) slowest, mean and fastest; what
  // the busiest rank sent through the decomposition, and the collectives.
  double compute_max = 0, compute_mean = 0, compute_min = 0;
  double messages = 0, kbytes = 0, collectives = 0;
};

// Times b.steps steps of the state of p on the ranks of comm (after the warm-up strain).
BenchResult time_steps(const Params& p, const BenchOptions& b, MPI_Comm comm, bool check_options) {
  PetscResistanceSolver solver(comm, p.pc_lag, p.pc_lag_factor_cost);
  SpatialDomain domain(comm, p);
  const Configuration c = initial_configuration(p);
  State whole(p), s(p);
  whole.box = c.box;
  whole.particles = c.particles;
  domain.distribute(whole, s);
  Dynamics dyn(p, solver, domain);
  set_stage_logging(false);  // -log_view: the timed steps only
  dyn.begin_step(s);
  if (check_options) reject_unused_options();
  // A state that shear-jams has no steps per strain to time: stop instead of spinning.
  JamDetector jam(jam_rate(p), p.jam_steps);
  while (s.box.strain < b.warmup_strain) {
    const double before = s.box.strain, dt = dyn.finish_step(s);
    if (p.control == Control::stress && jam.update((s.box.strain - before) / dt))
      throw OptionError("the state shear-jammed during the warm-up, at strain " + std::to_string(s.box.strain) +
                        " (eta_r above -jam_viscosity): nothing to time; choose a lower -phi or -stress");
    dyn.begin_step(s);
  }
  reset_stage_clock();
  domain.reset_comm_stats();
  set_stage_logging(true);
  long iterations = 0, solves = 0, iterations_E = 0, iterations_P = 0, rejections = 0;
  long rules[kStepRules] = {};
  MPI_Barrier(comm);
  const double strain0 = s.box.strain, t0 = wall_seconds(), c0 = cpu_seconds();
  for (PetscInt k = 0; k < b.steps; ++k) {
    dyn.finish_step(s);
    ++rules[static_cast<int>(dyn.step_rule())];
    rejections += dyn.rejections();
    const Evaluation& e = dyn.begin_step(s);
    iterations += e.solve_E.iterations + e.solve_P.iterations;
    iterations_E += e.solve_E.iterations;
    iterations_P += e.solve_P.iterations;
    solves += p.control == Control::stress ? 2 : 1;
  }
  set_stage_logging(false);  // nor the evaluation below that counts the contacts
  BenchResult r;
  r.ranks = domain.ranks();
  r.N = static_cast<int>(domain.sum(s.particles.owned()));
  // The slowest rank sets the pace.
  r.per_step = domain.max(wall_seconds() - t0) / b.steps;
  r.cpu_per_step = domain.max(cpu_seconds() - c0) / b.steps;
  const double dstrain = s.box.strain - strain0;
  r.steps_per_strain = dstrain > 0 ? b.steps / dstrain : 0;
  r.its_per_solve = solves ? double(iterations) / solves : 0.0;
  r.its_E = double(iterations_E) / b.steps;
  r.its_P = double(iterations_P) / b.steps;
  for (int k = 0; k < kStepRules; ++k) r.rule_fraction[k] = double(rules[k]) / b.steps;
  r.rejections_per_step = double(rejections) / b.steps;
  for (int k = 0; k < kStageCount; ++k) r.stage[k] = domain.max(stage_seconds(static_cast<Stage>(k))) / b.steps;
  const Domain::CommStats sent = domain.comm_stats();  // before the reductions below add to it
  double compute = 0;
  for (Stage st : {Stage::pairs, Stage::assembly, Stage::solve, Stage::update}) compute += stage_seconds(st) / b.steps;
  r.compute_max = domain.max(compute);
  r.compute_min = -domain.max(-compute);
  r.compute_mean = domain.sum(compute) / domain.ranks();
  r.messages = domain.max(double(sent.messages)) / b.steps;
  r.kbytes = domain.max(sent.bytes) / 1e3 / b.steps;
  r.collectives = double(sent.collectives) / b.steps;
  struct rusage ru;
  getrusage(RUSAGE_SELF, &ru);
  r.kb_per_particle = domain.sum(double(ru.ru_maxrss)) / r.N;  // all ranks' peak memory per particle
  r.pairs = static_cast<std::size_t>(domain.sum(double(s.pairs.pairs().size())));
  r.solver = solver.description();
  r.separator = solver.separator_fronts();
  r.max_separator = solver.max_separator_unknowns();
  r.supernode_rows = static_cast<long>(domain.sum(double(solver.supernode_rows())));
  r.supernode_root = solver.supernode_root_rows();
  r.factor_blocks = static_cast<long>(domain.sum(double(solver.factor_blocks())));
  r.single_blocks = solver.single_precision_blocks();
  r.single_ranks = static_cast<int>(domain.sum(solver.single_precision_passes() ? 1.0 : 0.0));
  if (solver.adaptive_lag()) r.factor_cost = solver.factor_cost(), r.factor_work = solver.factor_work_per_block();
  r.contacts = static_cast<std::size_t>(domain.sum(double(dyn.begin_step(s).forces.contacts.size())));
  return r;
}

void print_result(const Params& p, const BenchOptions& b, const BenchResult& r) {
  std::printf("bench: N = %d, phi = %.4f, stress = %g, mu_r = %g, ranks = %d, steps = %d, "
              "pairs held = %zu, contacts held = %zu (pairs across slabs counted on both sides)\n",
              r.N, p.phi, p.stress, p.mu_r, r.ranks, static_cast<int>(b.steps), r.pairs, r.contacts);
  std::printf("  solver             %s\n", r.solver.c_str());
  if (r.separator.unknowns > 0) {
    const PetscResistanceSolver::SeparatorFronts& s = r.separator;
    std::printf("  separator          %10ld unknowns, largest front %ld (%s; -pc_thicken_max_separator %ld)\n",
                s.unknowns, s.largest_front, s.largest_front > r.max_separator ? "above the limit: MUMPS" : "the tree",
                r.max_separator);
    std::printf("  separator tree     depth %d, %.4g Gflop per factorisation on its costliest path, %.4g in all\n",
                s.depth, 1e-9 * s.critical_path_flops, 1e-9 * s.total_flops);
  }
  if (r.supernode_rows > 0)
    std::printf("  supernodes         %10ld block rows of the factor in dense panels (-pc_thicken_supernode_rows %ld)\n",
                r.supernode_rows, r.supernode_root);
  if (r.factor_blocks > 0)
    std::printf("  factor             %10ld blocks of L (%.1f MB; lagged passes in single precision on %d of %d ranks, "
                "-pc_thicken_single_precision_blocks %ld)\n",
                r.factor_blocks, 72e-6 * r.factor_blocks, r.single_ranks, r.ranks, r.single_blocks);
  if (r.factor_cost > 0)
    std::printf("  lag                adaptive, a factorisation priced at %.1f CG iterations (-thicken_pc_lag_factor_cost; "
                "factorisation work per block of L %.1f)\n",
                r.factor_cost, r.factor_work);
  std::printf("  build              %s (%s)\n", code_build().c_str(), used_instruction_sets().c_str());
  std::printf("  time per step      %10.4f ms (CPU %.4f ms)\n", 1e3 * r.per_step, 1e3 * r.cpu_per_step);
  std::printf("  steps per strain   %10.0f\n", r.steps_per_strain);
  std::printf("  dt set by         ");
  for (int k = 0; k < kStepRules; ++k)
    std::printf(" %s %.0f %%%s", to_string(static_cast<StepRule>(k)), 100 * r.rule_fraction[k], k + 1 < kStepRules ? "," : "");
  std::printf(" (%.3f rejected predictors per step)\n", r.rejections_per_step);
  std::printf("  time per strain    %10.2f s\n", r.per_step * r.steps_per_strain);
  std::printf("  KSP its per solve  %10.2f (V^E %.2f, V^P %.2f)\n", r.its_per_solve, r.its_E, r.its_P);
  std::printf("  peak memory        %10.2f kB per particle (all ranks)\n", r.kb_per_particle);
  if (r.ranks > 1)
    std::printf("  per rank           compute %.4f / %.4f / %.4f ms per step (slowest / mean / fastest); the busiest "
                "rank sends %.1f messages, %.1f kB per step through the decomposition; %.1f collectives per step\n",
                1e3 * r.compute_max, 1e3 * r.compute_mean, 1e3 * r.compute_min, r.messages, r.kbytes, r.collectives);
  for (int k = 0; k < kStageCount; ++k)
    std::printf("  stage %-9s   %10.4f ms/step (%4.1f %%)\n", stage_name(static_cast<Stage>(k)),
                1e3 * r.stage[k], 100 * r.stage[k] / r.per_step);
}

void print_bench_line(const BenchResult& r, double efficiency) {
  std::printf("BENCH N=%d ranks=%d ms_per_step=%.4f cpu_ms_per_step=%.4f steps_per_strain=%.1f "
              "s_per_strain=%.3f ksp_its=%.2f kB_per_particle=%.2f",
              r.N, r.ranks, 1e3 * r.per_step, 1e3 * r.cpu_per_step, r.steps_per_strain,
              r.per_step * r.steps_per_strain, r.its_per_solve, r.kb_per_particle);
  for (int k = 0; k < kStageCount; ++k) std::printf(" %s_ms=%.4f", stage_name(static_cast<Stage>(k)), 1e3 * r.stage[k]);
  for (int k = 0; k < kStepRules; ++k) std::printf(" rule_%s=%.3f", to_string(static_cast<StepRule>(k)), r.rule_fraction[k]);
  std::printf(" rejections=%.3f compute_max_ms=%.4f compute_mean_ms=%.4f compute_min_ms=%.4f messages=%.1f kB_sent=%.1f "
              "collectives=%.1f", r.rejections_per_step, 1e3 * r.compute_max, 1e3 * r.compute_mean, 1e3 * r.compute_min,
              r.messages, r.kbytes, r.collectives);
  std::printf(" separator=%ld largest_front=%ld separator_gflop=%.4g", r.separator.unknowns, r.separator.largest_front,
              1e-9 * r.separator.critical_path_flops);
  if (efficiency > 0) std::printf(" efficiency=%.3f", efficiency);
  std::printf("\n");
}

}  // namespace

int command_bench() {
  if (help_requested() && is_root())
    std::printf("\nbench:\n  -bench_steps <50>  [an integer, bench_steps >= 1]\n      steps timed\n"
                "  -bench_warmup_strain <0.05>  [a real number, bench_warmup_strain >= 0]\n      strain sheared before timing\n"
                "  -bench_scaling <none>  [strong | weak]\n      time on 1, 2, 4, ... of the ranks (weak: N per rank fixed at -N)\n");
  if (help_requested() && !petsc_help_requested()) return 0;
  const Params p = read_params();
  const BenchOptions b = read_bench_options();
  if (help_requested()) {  // -help_petsc: the solver prints PETSc's options
    PetscResistanceSolver solver(PETSC_COMM_WORLD, p.pc_lag);
    return 0;
  }
  const int size = world_rank_count();
  if (b.scaling.empty()) {
    const BenchResult r = time_steps(p, b, PETSC_COMM_WORLD, true);
    if (is_root()) {
      print_result(p, b, r);
      print_bench_line(r, 0);
    }
    return 0;
  }
  // Scaling: the same benchmark on the first k ranks, k = 1, 2, 4, ..., size; the others wait.
  std::vector<int> counts;
  for (int k = 1; k < size; k *= 2) counts.push_back(k);
  counts.push_back(size);
  int rank = 0;
  MPI_Comm_rank(PETSC_COMM_WORLD, &rank);
  double reference = 0;
  if (is_root())
    std::printf("%s scaling, %s: ranks, N, ms/step, efficiency against 1 rank\n", b.scaling.c_str(),
                b.scaling == "weak" ? "N per rank fixed" : "N fixed");
  for (int k : counts) {
    MPI_Comm comm;
    MPI_Comm_split(PETSC_COMM_WORLD, rank < k ? 0 : MPI_UNDEFINED, rank, &comm);
    Params q = p;
    if (b.scaling == "weak") q.N = p.N * k;
    BenchResult r;
    if (comm != MPI_COMM_NULL) {
      r = time_steps(q, b, comm, k == counts.front());
      MPI_Comm_free(&comm);
    }
    MPI_Barrier(PETSC_COMM_WORLD);
    if (!is_root()) continue;
    if (k == 1) reference = r.per_step;
    // Strong: T1 / (k Tk); weak: T1 / Tk.
    const double efficiency = b.scaling == "weak" ? reference / r.per_step : reference / (k * r.per_step);
    print_result(q, b, r);
    print_bench_line(r, efficiency);
    std::fflush(stdout);
  }
  return 0;
}

}  // namespace thicken
