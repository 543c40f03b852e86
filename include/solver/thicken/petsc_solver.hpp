// The resistance problem on PETSc: R_FU as a sparse symmetric matrix with block size 3 (SBAIJ),
// solved with KSP. Defaults: CG preconditioned by a sparse Cholesky factorisation, the
// registered PC type "thicken" (thicken's block Cholesky on one rank; across ranks the
// subdomain Cholesky or MUMPS called directly; all in a nested-dissection order of the
// particles; src/solver/thicken_pc.hpp), reused while that pays (adaptive -thicken_pc_lag 0)
// or every -thicken_pc_lag assemblies (a failed lagged solve is refactorised and retried;
// src/solver/lag_policy.hpp). Every -ksp_*, -pc_* and -mat_type option overrides them. The
// nonzero pattern (and so the symbolic factorisation) is kept while the pair list is unchanged.
#pragma once
#include "thicken/resistance_solver.hpp"
#include <petscksp.h>
#include <algorithm>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

namespace thicken {

class CrossRankProduct;
class LagPolicy;
class LockstepCG;
class ThickenPC;

// The preconditioner's lag, for checkpoints: assemblies since the last factorisation and,
// when the next assembly is to reuse that factor, the matrix it was computed from (CSR of
// the rows of this rank; only meaningful for a restart on the same rank count and pattern).
struct LagCounts {
  long since_factor = 0;    // assemblies since the last factorisation
  long lag_iterations = 0;  // extra CG iterations of the lagged assemblies since then
  long assembly_iterations = 0, assembly_solves = 0;  // of the solves since the last assembly
  long first_lag_extra = 0;  // extra iterations of the last cycle's first lagged assembly
  long cycles_unlagged = 0;  // factorisations since a lagged assembly was last tried
  long probe_interval = 8;   // factorisations between such tries: doubled after each that did not pay
};
struct SolverLag {
  LagCounts counts;  // what the (adaptive) lag decides from
  std::int64_t first_row = 0;  // global (scalar) row of row_start[0]
  std::vector<std::int64_t> row_start, columns;  // empty: the next assembly refactorises
  std::vector<double> values;

  // The checkpoint's /solver section, written or read through io (its number, integer,
  // optional_integer and array; io/checkpoint.cpp): S is SolverLag or const SolverLag. The
  // optional counts came within one format version and read as 0 where absent.
  template <class Io, class S>
  static void checkpoint_section(Io& io, S& s) {
    io.group("solver");
    io.integer("since_factor", s.counts.since_factor);
    io.optional_integer("lag_iterations", s.counts.lag_iterations);
    io.optional_integer("assembly_iterations", s.counts.assembly_iterations);
    io.optional_integer("assembly_solves", s.counts.assembly_solves);
    io.optional_integer("first_lag_extra", s.counts.first_lag_extra);
    io.optional_integer("cycles_unlagged", s.counts.cycles_unlagged);
    io.optional_integer("probe_interval", s.counts.probe_interval);
    io.array("factor_row_start", s.row_start);
    io.array("factor_columns", s.columns);
    io.array("factor_values", s.values);
  }
};

class PetscResistanceSolver : public ResistanceSolver {
 public:
  // Defaults of the options of the thicken PC (the help lists them, parameter_table.cpp).
  static constexpr long kSupernodeRows = 300;            // -pc_thicken_supernode_rows
  static constexpr long kSinglePrecisionBlocks = 70000;  // -pc_thicken_single_precision_blocks (about 5 MB of L)
  static constexpr long kMaxSeparator = 3000;            // -pc_thicken_max_separator
  // pc_lag: refactorise every pc_lag assemblies, or 0 for the adaptive lag, which counts a
  // factorisation as factor_cost CG iterations (-thicken_pc_lag_factor_cost; 0: the default,
  // factor_cost()).
  PetscResistanceSolver(MPI_Comm comm, int pc_lag, double factor_cost = 0);
  ~PetscResistanceSolver() override;
  PetscResistanceSolver(const PetscResistanceSolver&) = delete;
  PetscResistanceSolver& operator=(const PetscResistanceSolver&) = delete;

  void begin_assembly(int n, const std::vector<std::int64_t>& rows, const std::vector<PairIndex>& pattern,
                      bool pattern_changed) override;
  void add_self(int i, double translation, double rotation) override;
  void add_pair(int pair, int i, int j, const Mat6& block) override;
  void end_assembly() override;
  SolveStats solve(const std::vector<double>& rhs, std::vector<double>& x, const char* what) override;
  // With a fresh factor both systems in one application of it (PCMatApply: the factorisations
  // solve the two columns in one pass); with a lagged one CG for both in lockstep, each
  // application of the factor one pass for both columns.
  std::pair<SolveStats, SolveStats> solve_two(const std::vector<double>& rhs1, std::vector<double>& x1,
                                              const char* what1, const std::vector<double>& rhs2,
                                              std::vector<double>& x2, const char* what2) override;
  void multiply(const std::vector<double>& x, std::vector<double>& y) override;
  // y_k = R x_k for two columns, in one pass over R where that is available (one rank with
  // the block Cholesky's SBAIJ storage; across ranks MPISBAIJ, by CrossRankProduct).
  void multiply(const std::vector<double>* const x[2], std::vector<double>* const y[2]);
  bool fuses_products() const;  // whether multiply (two columns) and the lockstep CG fuse the columns
  void set_relative_tolerance(double rtol, double looser = 1) override;

  KSP ksp() const { return ksp_; }
  // The Krylov method and factorisation in use, e.g. "cg + MUMPS Cholesky in thicken's
  // nested-dissection order, adaptive lag" (for benchmark and run reports).
  std::string description() const;
  long factorisations() const;  // numeric factorisations so far
  // Pairs of lagged solves by the lockstep CG so far, and those it gave up on (a breakdown, or
  // no convergence), which solve_two then solved one by one.
  struct LockstepCounts {
    long solved = 0, failed = 0;
  };
  const LockstepCounts& lockstep_counts() const { return lockstep_counts_; }
  // Across ranks with the thicken PC, at the last new pattern: the separator (particles coupled
  // to a lower rank's) and the fronts of its elimination tree (src/solver/separator_tree.hpp);
  // zeros otherwise. max_separator_unknowns: the limit on the largest front
  // (-pc_thicken_max_separator) above which MUMPS factorises instead; 0 on one rank.
  struct SeparatorFronts {
    long unknowns = 0;        // of the whole separator
    long largest_front = 0;   // unknowns
    int depth = 0;            // of the tree, log₂ of the rank count rounded up
    double critical_path_flops = 0, total_flops = 0;  // of one factorisation
  };
  SeparatorFronts separator_fronts() const;
  long max_separator_unknowns() const;
  // This rank's block rows that the block Cholesky factorises in supernodes (0 with another
  // factorisation, or below -pc_thicken_supernode_rows); supernode_root_rows() is that threshold.
  long supernode_rows() const;
  long supernode_root_rows() const;
  // This rank's factor in thicken's own Cholesky (0 and false with another factorisation): its
  // strictly lower 3×3 blocks, and whether the lagged passes read its single-precision copy
  // (from -pc_thicken_single_precision_blocks, single_precision_blocks(), on).
  long factor_blocks() const;
  double factor_work_per_block() const;  // BlockCholesky::factor_work_per_block (across ranks the largest); 0 without
  bool single_precision_passes() const;
  long single_precision_blocks() const;  // −1 with -ksp_type preonly
  // The adaptive lag's price of a factorisation in CG iterations: -thicken_pc_lag_factor_cost,
  // or the default for the factorisation in use (LagPolicy::default_factor_cost).
  double factor_cost() const;
  bool adaptive_lag() const;  // -thicken_pc_lag 0 with a Krylov method (preonly factorises every solve)

  SolverLag lag_state() const;
  // Applied by the next begin_assembly that keeps the pattern (a new pattern refactorises
  // anyway): the factor is recomputed from the saved matrix, so that the lagged solves that
  // follow are those of the uninterrupted run.
  void restore_lag(SolverLag lag) { pending_lag_ = std::move(lag); }

 private:
  MPI_Comm comm_;
  std::unique_ptr<LagPolicy> policy_;  // when to refactorise
  KSP ksp_ = nullptr;
  ThickenPC* own_ = nullptr;  // the KSP's PC when it is of type thicken (owned by the PC)
  bool petsc_mumps_ = false;  // another PC factorising with PETSc's MUMPS (the lag's default price)
  double rtol_ = 1e-7;               // the configured relative tolerance (-ksp_rtol)
  double tolerance_ = 1e-7;          // the current one: rtol_, or looser for a predictor
  bool direct_ = false;              // -ksp_type preonly: no warm start
  bool correction_ = false;          // a warm start is solved for as a correction (below)
  bool factor_pc_ = false;           // the preconditioner is a factorisation (thicken, Cholesky, LU)
  bool view_ = false;                // -ksp_view: solve_two shows the KSP after each pair, as KSPSolve does
  void view_after_solve();
  int n_ = -1;                       // owned particles (block rows of this rank)
  std::vector<PetscInt> rows_;       // global block row per local particle
  bool reorder_ = false;             // one rank: rows by nested dissection
  std::vector<PetscInt> position_;   // block of particle i in this rank's vectors (empty: i)
  bool upper_only_ = true;  // SBAIJ (default) or a full-storage type from -mat_type
  Mat A_ = nullptr;
  Vec b_ = nullptr, x_ = nullptr, r_ = nullptr, d_ = nullptr;  // rhs, solution, residual, correction
  Mat rhs_two_ = nullptr, x_two_ = nullptr;  // two right-hand sides and solutions (dense columns)
  // Two columns' products and preconditioner applications through PETSc vectors: lock_[0][c]
  // the input of column c, lock_[1][c] the output.
  Vec lock_[2][2] = {};
  std::vector<double> product_in_, product_out_;  // multiply(x[2], y[2]): the columns interleaved
  // The lockstep CG on interleaved vectors (lockstep_cg.hpp), its right-hand sides and iterates.
  std::unique_ptr<LockstepCG> lockstep_;
  LockstepCounts lockstep_counts_;
  std::vector<double> lock_rhs_, lock_x_;
  class LockstepOperator;
  // Two particle-ordered columns (nullptr: zero) into interleaved vectors in this rank's row
  // order, and back.
  void interleave(const std::vector<double>* const in[2], std::vector<double>& out) const;
  void deinterleave(const std::vector<double>& in, std::vector<double>* const out[2]) const;
  std::unique_ptr<CrossRankProduct> cross_;  // across ranks: the two-column product (when fused)
  bool block_product_ = false;  // one rank with the block Cholesky: products by its SBAIJ kernel
  // y = R x for two interleaved columns in one pass (only where fuses_products()).
  void multiply_interleaved(const double* x, double* y);
  void create_lockstep_vectors();  // lock_, made once per matrix size
  void destroy_operators();  // the matrix, its factor, the vectors
  void destroy_lockstep_vectors();
  // Both systems by CG with the lagged factor, in lockstep (see the definition); false if either
  // broke down or did not converge, for the caller to solve them one by one.
  bool lockstep_cg(const std::vector<double>& rhs1, std::vector<double>& x1, const std::vector<double>& rhs2,
                   std::vector<double>& x2, std::pair<SolveStats, SolveStats>& st);
  void choose_pc();  // the thicken PC unless the options name another preconditioner
  void choose_distributed_factor(const std::vector<PairIndex>& pattern);
  Mat factored_ = nullptr;  // copy of the matrix of the current factor (pc_lag > 1)
  std::optional<SolverLag> pending_lag_;
  // SBAIJ: blocks are added straight into PETSc's value array, at slots found once per
  // pattern, per owned particle (diagonal) and per pattern pair (MatSetValuesBlocked's search
  // was a tenth of the instructions of a step on one rank). Across ranks that is the array of
  // the diagonal part (pairs of two owned particles; a pair with a ghost, slot −1, goes through
  // MatSetValuesBlocked). values_ is set during an assembly only, into stored_.
  std::vector<PetscInt> diagonal_slot_, pair_slot_;
  Mat stored_ = nullptr;  // A_ (one rank) or its diagonal part: borrowed, not destroyed
  PetscScalar* values_ = nullptr;
  void find_block_slots(const std::vector<PairIndex>& pattern);
  void create_matrix(int n, const std::vector<PairIndex>& pattern);
  bool mine(int local) const { return local < n_; }
  void keep_factored_matrix();
  // Hands KSP the matrix: its next solve refactorises, or reuses the factor (lagged).
  void set_operators(bool lagged);
  void apply_lag(const SolverLag& lag);
  std::string factor_failure() const;  // the thicken PC's diagnosis of its last failure
  PetscReal residual_norm(Vec x, Vec b);  // |b − R x|, the residual left in r_
  // KSPSolve of R x_ = b_ from the warm start x (or from zero); the iterations and the final
  // residual norm into `its` and `residual`.
  KSPConvergedReason krylov_solve(const std::vector<double>& x, PetscInt& its, PetscReal& residual);
  void to_vec(const std::vector<double>& in, Vec v) const;
  void from_vec(Vec v, std::vector<double>& out) const;
};

// Mirrors the thicken stages (stages.hpp) into PETSc's log, so -log_view shows them.
void install_petsc_stage_hook();
// Whether PETSc's log records the events and times of those stages (on by default); `thicken
// bench` turns it off for the warm-up, so that -log_view shows the timed steps only.
void set_stage_logging(bool active);

}  // namespace thicken
