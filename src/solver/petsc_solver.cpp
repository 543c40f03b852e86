#include "thicken/petsc_solver.hpp"
#include "petsc_check.hpp"
#include "thicken/block_cholesky.hpp"
#include "thicken/lockstep_cg.hpp"
#include "thicken/cross_rank_product.hpp"
#include "thicken/mumps_cholesky.hpp"
#include "thicken/ordering.hpp"
#include "thicken/stages.hpp"
#include "thicken/subdomain_cholesky.hpp"
#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

namespace thicken {

// The first 3n entries of `in` (this rank's particles; ghost entries follow them), block i at
// local row position_[i].
void PetscResistanceSolver::to_vec(const std::vector<double>& in, Vec v) const {
  if (in.size() < static_cast<std::size_t>(3 * n_)) throw SolveError("vector shorter than the system");
  PetscScalar* a;
  check(VecGetArray(v, &a), "VecGetArray");
  if (position_.empty()) std::memcpy(a, in.data(), 3 * n_ * sizeof(double));
  else
    for (int i = 0; i < n_; ++i) std::memcpy(a + 3 * position_[i], in.data() + 3 * i, 3 * sizeof(double));
  check(VecRestoreArray(v, &a), "VecRestoreArray");
}

void PetscResistanceSolver::from_vec(Vec v, std::vector<double>& out) const {
  const PetscScalar* a;
  check(VecGetArrayRead(v, &a), "VecGetArrayRead");
  if (out.size() < static_cast<std::size_t>(3 * n_)) out.resize(3 * n_);
  if (position_.empty()) std::copy(a, a + 3 * n_, out.begin());
  else
    for (int i = 0; i < n_; ++i) std::copy(a + 3 * position_[i], a + 3 * position_[i] + 3, out.begin() + 3 * i);
  check(VecRestoreArrayRead(v, &a), "VecRestoreArrayRead");
}

namespace {

// Column c of the interleaved a (unknown u of column c at [2u + c]) into v (this rank's
// entries), and back.
void column_to_vec(const double* a, int c, Vec v) {
  PetscInt size;
  PetscScalar* out;
  check(VecGetLocalSize(v, &size), "VecGetLocalSize");
  check(VecGetArrayWrite(v, &out), "VecGetArrayWrite");
  for (PetscInt u = 0; u < size; ++u) out[u] = a[2 * u + c];
  check(VecRestoreArrayWrite(v, &out), "VecRestoreArrayWrite");
}

void vec_to_column(Vec v, int c, double* a) {
  PetscInt size;
  const PetscScalar* in;
  check(VecGetLocalSize(v, &size), "VecGetLocalSize");
  check(VecGetArrayRead(v, &in), "VecGetArrayRead");
  for (PetscInt u = 0; u < size; ++u) a[2 * u + c] = in[u];
  check(VecRestoreArrayRead(v, &in), "VecRestoreArrayRead");
}

}  // namespace

PetscResistanceSolver::PetscResistanceSolver(MPI_Comm comm, int pc_lag, double factor_cost)
    : comm_(comm), pc_lag_(pc_lag < 0 ? 0 : pc_lag), factor_cost_(factor_cost) {
  int size = 1;
  MPI_Comm_size(comm_, &size);
  check(KSPCreate(comm_, &ksp_), "KSPCreate");
  // An exception below (a refused option) leaves no destructor to run: the KSP goes with it.
  struct KspGuard {
    KSP* ksp;
    ~KspGuard() {
      if (ksp) KSPDestroy(ksp);
    }
  } guard{&ksp_};
  check(KSPSetType(ksp_, KSPCG), "KSPSetType");
  PC pc;
  check(KSPGetPC(ksp_, &pc), "KSPGetPC");
  check(PCSetType(pc, PCCHOLESKY), "PCSetType");
  if (size == 1) {
    // For -pc_factor_mat_solver_type petsc: SBAIJ is factorised in its own order, and the
    // particles are numbered by nested dissection.
    check(PCFactorSetMatSolverType(pc, MATSOLVERPETSC), "PCFactorSetMatSolverType");
    check(PCFactorSetMatOrderingType(pc, MATORDERINGNATURAL), "PCFactorSetMatOrderingType");
  } else {
    check(PCFactorSetMatSolverType(pc, MATSOLVERMUMPS), "PCFactorSetMatSolverType");
  }
  // No divergence test: a warm start from a much larger previous solution is legitimate.
  // Relative tolerance 10⁻⁷ of the true residual |b − R x| (not CG's preconditioned norm,
  // which with a lagged factor takes twice the iterations for the same solution): its error
  // on γ(t) is 10⁻⁴ of the time-step error (scripts/accuracy-check, docs/performance.md).
  check(KSPSetTolerances(ksp_, 1e-7, 1e-30, 1e300, 500), "KSPSetTolerances");
  check(KSPSetFromOptions(ksp_), "KSPSetFromOptions");
  check(KSPGetTolerances(ksp_, &rtol_, nullptr, nullptr, nullptr), "KSPGetTolerances");
  // Unless the options name a preconditioner, a factorisation package or ordering, or a matrix
  // type other than SBAIJ (which the block Cholesky reads): on one rank thicken's block
  // Cholesky (faster than PETSc's factorisation of the same matrix and than MUMPS at every size
  // measured, docs/performance.md, "Measurements behind the code"); across ranks
  // the subdomain Cholesky (each rank's interior by the block Cholesky, the separator dense)
  // while the separator has at most -pc_subdomain_max_separator unknowns, else MUMPS, called
  // directly to factorise in our nested-dissection order (its own, PORD or AMF without METIS,
  // cost 19–22 % more flops; -pc_factor_mat_solver_type mumps is PETSc's interface). The
  // -mat_mumps_* options apply to both MUMPS routes.
  PetscBool pc_given = PETSC_FALSE, package_given = PETSC_FALSE, ordering_given = PETSC_FALSE, type_given = PETSC_FALSE;
  check(PetscOptionsHasName(nullptr, nullptr, "-pc_type", &pc_given), "PetscOptionsHasName");
  check(PetscOptionsHasName(nullptr, nullptr, "-pc_factor_mat_solver_type", &package_given), "PetscOptionsHasName");
  check(PetscOptionsHasName(nullptr, nullptr, "-pc_factor_mat_ordering_type", &ordering_given), "PetscOptionsHasName");
  char mat_type[64] = "";
  check(PetscOptionsGetString(nullptr, nullptr, "-mat_type", mat_type, sizeof mat_type, &type_given),
        "PetscOptionsGetString");
  const bool sbaij = !type_given || std::strcmp(mat_type, MATSBAIJ) == 0 || std::strcmp(mat_type, MATSEQSBAIJ) == 0;
  // The block Cholesky's supernodes, from a top separator of -pc_supernode_rows block rows.
  PetscInt supernode_rows = BlockCholesky::kSupernodalRoot;
  check(PetscOptionsGetInt(nullptr, nullptr, "-pc_supernode_rows", &supernode_rows, nullptr), "PetscOptionsGetInt");
  if (supernode_rows < 0)
    throw SolveError("option -pc_supernode_rows: " + std::to_string(supernode_rows) +
                     " is outside the allowed range [0, inf) (block rows of the top separator from which the block "
                     "Cholesky uses supernodes; 0: never)");
  const int chain = BlockCholesky::kSupernodeChain, root = static_cast<int>(supernode_rows);
  supernode_root_rows_ = root;
  if (!pc_given && !package_given) {
    if (size == 1) {
      if (sbaij && !ordering_given) {
        block_ = std::make_unique<BlockCholesky>();
        block_->set_supernodes(chain, root);
        use_block_cholesky(pc, block_.get());
      }
    } else if (sbaij) {
      PetscInt max_separator = max_separator_;
      PetscBool given = PETSC_FALSE;
      check(PetscOptionsGetInt(nullptr, nullptr, "-pc_subdomain_max_separator", &max_separator, &given),
            "PetscOptionsGetInt");
      if (max_separator < 0)
        throw SolveError("option -pc_subdomain_max_separator: " + std::to_string(max_separator) +
                         " is outside the allowed range [0, inf) (unknowns of the separator; 0: always MUMPS)");
      max_separator_ = max_separator;
      subdomain_ = std::make_unique<SubdomainCholesky>(comm_);
      subdomain_->set_supernodes(chain, root);
      use_subdomain_cholesky(pc, subdomain_.get());
      if (mumps_cholesky_available()) mumps_ = std::make_unique<MumpsCholesky>(comm_);
    } else if (mumps_cholesky_available()) {
      mumps_ = std::make_unique<MumpsCholesky>(comm_);
      use_mumps_cholesky(pc, mumps_.get());
    }
  }
  reorder_ = size == 1 && !mumps_ && !subdomain_;  // MUMPS takes the order as PERM_IN
  factor_cost_given_ = factor_cost_ > 0;
  PetscBool factor_pc = mumps_ || block_ || subdomain_ ? PETSC_TRUE : PETSC_FALSE;
  if (!factor_pc)
    check(PetscObjectTypeCompareAny((PetscObject)pc, &factor_pc, PCCHOLESKY, PCLU, ""), "PetscObjectTypeCompareAny");
  factor_pc_ = factor_pc;
  MatSolverType solver_type = nullptr;
  if (factor_pc && !mumps_ && !block_ && !subdomain_)
    check(PCFactorGetMatSolverType(pc, &solver_type), "PCFactorGetMatSolverType");
  mumps_factor_ = uses_mumps() || (solver_type && std::strcmp(solver_type, MATSOLVERMUMPS) == 0);
  tolerance_ = rtol_;
  KSPType type;
  check(KSPGetType(ksp_, &type), "KSPGetType");
  direct_ = std::strcmp(type, KSPPREONLY) == 0;
  if (direct_) pc_lag_ = 1;  // no Krylov correction: a lagged factor would be wrong
  PetscBool norm_given = PETSC_FALSE;
  check(PetscOptionsHasName(nullptr, nullptr, "-ksp_norm_type", &norm_given), "PetscOptionsHasName");
  if (std::strcmp(type, KSPCG) == 0 && !norm_given)
    check(KSPSetNormType(ksp_, KSP_NORM_UNPRECONDITIONED), "KSPSetNormType");
  KSPNormType norm;
  check(KSPGetNormType(ksp_, &norm), "KSPGetNormType");
  // Warm start from the previous solution, except for a pure direct solve. With the true
  // residual as the stopping norm it is solved for as a correction from zero (krylov_solve);
  // otherwise KSP starts from it.
  correction_ = !direct_ && norm == KSP_NORM_UNPRECONDITIONED;
  check(KSPSetInitialGuessNonzero(ksp_, direct_ || correction_ ? PETSC_FALSE : PETSC_TRUE),
        "KSPSetInitialGuessNonzero");
  // The lockstep CG's passes over a factor of at least -pc_single_precision_blocks strictly
  // lower blocks read its single-precision copy (BlockCholesky::Precision); a fresh factor's
  // own solve stays in double. Never without a Krylov method to correct it.
  PetscInt single_from = kSinglePrecisionBlocks;
  check(PetscOptionsGetInt(nullptr, nullptr, "-pc_single_precision_blocks", &single_from, nullptr),
        "PetscOptionsGetInt");
  if (single_from < -1)
    throw SolveError("option -pc_single_precision_blocks: " + std::to_string(single_from) +
                     " is outside the allowed range [-1, inf) (strictly lower blocks of the factor from which the "
                     "lagged solves read it in single precision; -1: never)");
  if (direct_) single_from = -1;
  single_precision_blocks_ = single_from;
  if (block_) block_->set_single_precision_from(single_from);
  if (subdomain_) subdomain_->set_single_precision_from(single_from);
  install_petsc_stage_hook();
  guard.ksp = nullptr;
}

PetscResistanceSolver::~PetscResistanceSolver() {
  KSPDestroy(&ksp_);
  MatDestroy(&A_);
  MatDestroy(&factored_);
  VecDestroy(&b_);
  VecDestroy(&x_);
  VecDestroy(&r_);
  VecDestroy(&d_);
  MatDestroy(&rhs_two_);
  MatDestroy(&x_two_);
  destroy_lockstep_vectors();
}

void PetscResistanceSolver::create_lockstep_vectors() {
  if (!lock_[0][0])
    for (auto& side : lock_)
      for (Vec& v : side) check(VecDuplicate(b_, &v), "VecDuplicate");
}

void PetscResistanceSolver::destroy_lockstep_vectors() {
  for (auto& side : lock_)
    for (Vec& v : side) VecDestroy(&v);
}

void PetscResistanceSolver::create_matrix(int n, const std::vector<PairIndex>& pattern) {
  // Migration changes this rank's share of the rows: KSP cannot take operators of another
  // local size without a reset (which keeps its type and options; collective, so every rank
  // resets when one must).
  int resize = A_ && n != n_ ? 1 : 0;
  MPI_Allreduce(MPI_IN_PLACE, &resize, 1, MPI_INT, MPI_MAX, comm_);
  if (resize) check(KSPReset(ksp_), "KSPReset");
  MatDestroy(&A_);
  MatDestroy(&factored_);
  VecDestroy(&b_);
  VecDestroy(&x_);
  VecDestroy(&r_);
  VecDestroy(&d_);
  MatDestroy(&rhs_two_);
  MatDestroy(&x_two_);
  destroy_lockstep_vectors();
  n_ = n;
  if (mumps_) mumps_->forget_pattern();
  if (block_) block_->forget_pattern();
  if (subdomain_) {
    subdomain_->forget_pattern();
    choose_distributed_factor(pattern);
  }
  // Block nonzeros per block row of this rank, in the diagonal (owned columns) and off-diagonal
  // parts: upper triangle only for SBAIJ, both triangles otherwise.
  std::vector<PetscInt> d_upper(n, 1), o_upper(n, 0), d_full(n, 1), o_full(n, 0);
  for (const auto& [i, j] : pattern) {
    const bool both = mine(i) && mine(j);
    for (int k : {i, j}) {
      if (!mine(k)) continue;
      const int other = k == i ? j : i, row = position_.empty() ? k : position_[k];
      ++(both ? d_full[row] : o_full[row]);
      if (rows_[k] < rows_[other]) ++(both ? d_upper[row] : o_upper[row]);
    }
  }
  check(MatCreate(comm_, &A_), "MatCreate");
  check(MatSetSizes(A_, 3 * n, 3 * n, PETSC_DETERMINE, PETSC_DETERMINE), "MatSetSizes");
  check(MatSetType(A_, MATSBAIJ), "MatSetType");
  check(MatSetBlockSize(A_, 3), "MatSetBlockSize");
  check(MatSetFromOptions(A_), "MatSetFromOptions");  // -mat_type aij|baij for CHOLMOD, GAMG, ...
  PetscBool sym = PETSC_FALSE;
  check(PetscObjectTypeCompareAny((PetscObject)A_, &sym, MATSBAIJ, MATSEQSBAIJ, MATMPISBAIJ, ""),
        "PetscObjectTypeCompareAny");
  upper_only_ = sym;
  if (upper_only_) {
    check(MatSeqSBAIJSetPreallocation(A_, 3, 0, d_upper.data()), "MatSeqSBAIJSetPreallocation");
    check(MatMPISBAIJSetPreallocation(A_, 3, 0, d_upper.data(), 0, o_upper.data()), "MatMPISBAIJSetPreallocation");
    check(MatSetOption(A_, MAT_IGNORE_LOWER_TRIANGULAR, PETSC_TRUE), "MatSetOption");
  } else {
    std::vector<PetscInt> d_scalar(3 * n), o_scalar(3 * n);
    for (int k = 0; k < 3 * n; ++k) d_scalar[k] = 3 * d_full[k / 3], o_scalar[k] = 3 * o_full[k / 3];
    check(MatSeqBAIJSetPreallocation(A_, 3, 0, d_full.data()), "MatSeqBAIJSetPreallocation");
    check(MatMPIBAIJSetPreallocation(A_, 3, 0, d_full.data(), 0, o_full.data()), "MatMPIBAIJSetPreallocation");
    check(MatSeqAIJSetPreallocation(A_, 0, d_scalar.data()), "MatSeqAIJSetPreallocation");
    check(MatMPIAIJSetPreallocation(A_, 0, d_scalar.data(), 0, o_scalar.data()), "MatMPIAIJSetPreallocation");
    check(MatSetOption(A_, MAT_SYMMETRIC, PETSC_TRUE), "MatSetOption");
  }
  // Every rank sets only its own rows: nothing to communicate at assembly.
  check(MatSetOption(A_, MAT_NO_OFF_PROC_ENTRIES, PETSC_TRUE), "MatSetOption");
  // Fix the pattern with explicit zero blocks, so pairs entering the lubrication range later
  // reuse it (and the symbolic factorisation).
  const PetscScalar zero[9] = {0};
  for (int i = 0; i < n; ++i)
    check(MatSetValuesBlocked(A_, 1, &rows_[i], 1, &rows_[i], zero, INSERT_VALUES), "MatSetValuesBlocked");
  for (const auto& [i, j] : pattern)
    for (int k : {i, j}) {
      const int other = k == i ? j : i;
      if (mine(k) && (!upper_only_ || rows_[k] < rows_[other]))
        check(MatSetValuesBlocked(A_, 1, &rows_[k], 1, &rows_[other], zero, INSERT_VALUES), "MatSetValuesBlocked");
    }
  check(MatAssemblyBegin(A_, MAT_FINAL_ASSEMBLY), "MatAssemblyBegin");
  check(MatAssemblyEnd(A_, MAT_FINAL_ASSEMBLY), "MatAssemblyEnd");
  check(MatSetOption(A_, MAT_NEW_NONZERO_LOCATION_ERR, PETSC_TRUE), "MatSetOption");
  if (block_) {  // one rank, SBAIJ: its products (KSP's, residuals) by the block Cholesky's kernel
    PetscErrorCode (*product)(Mat, Vec, Vec) = multiply_symmetric_blocks;
    check(MatSetOperation(A_, MATOP_MULT, reinterpret_cast<void (*)(void)>(product)), "MatSetOperation");
  }
  find_block_slots(pattern);
  check(MatCreateVecs(A_, &x_, &b_), "MatCreateVecs");
  cross_.reset();
  int ranks = 1;
  MPI_Comm_size(comm_, &ranks);
  if (ranks > 1 && upper_only_) {
    // The fused product needs owned particle k at local block k of the vectors.
    PetscInt first;
    check(MatGetOwnershipRange(A_, &first, nullptr), "MatGetOwnershipRange");
    bool in_order = true;
    for (int k = 0; k < n && in_order; ++k) in_order = rows_[k] == first / 3 + k;
    if (in_order) {
      cross_ = std::make_unique<CrossRankProduct>();
      cross_->create(b_, n, rows_, pattern);
    }
  }
  check(VecDuplicate(b_, &r_), "VecDuplicate");
  check(VecDuplicate(b_, &d_), "VecDuplicate");
  check(MatCreateDense(comm_, 3 * n, PETSC_DECIDE, PETSC_DETERMINE, 2, nullptr, &rhs_two_), "MatCreateDense");
  check(MatDuplicate(rhs_two_, MAT_DO_NOT_COPY_VALUES, &x_two_), "MatDuplicate");
  unfactored_ = true;  // a new pattern is always factorised afresh
}

void PetscResistanceSolver::begin_assembly(int n, const std::vector<std::int64_t>& rows,
                                           const std::vector<PairIndex>& pattern, bool pattern_changed) {
  if (pattern_changed || n != n_ || !A_) {
    if (reorder_) {  // one rank: rows in a fill-reducing order
      const std::vector<int> order = nested_dissection(n, pattern);
      position_.assign(order.begin(), order.end());
      rows_ = position_;
    } else {
      position_.clear();
      rows_.resize(rows.empty() ? n : rows.size());
      for (std::size_t k = 0; k < rows_.size(); ++k)
        rows_[k] = rows.empty() ? static_cast<PetscInt>(k) : static_cast<PetscInt>(rows[k]);
    }
    create_matrix(n, pattern);
  }
  if (pending_lag_) {
    if (!pattern_changed) apply_lag(*pending_lag_);
    pending_lag_.reset();
  }
  check(MatZeroEntries(A_), "MatZeroEntries");
  if (cross_) cross_->zero();
  if (!diagonal_slot_.empty()) check(MatSeqSBAIJGetArray(stored_, &values_), "MatSeqSBAIJGetArray");
}

void PetscResistanceSolver::find_block_slots(const std::vector<PairIndex>& pattern) {
  diagonal_slot_.clear();
  pair_slot_.clear();
  stored_ = nullptr;
  PetscBool seq_sbaij = PETSC_FALSE, mpi_sbaij = PETSC_FALSE;
  check(PetscObjectTypeCompare((PetscObject)A_, MATSEQSBAIJ, &seq_sbaij), "PetscObjectTypeCompare");
  check(PetscObjectTypeCompare((PetscObject)A_, MATMPISBAIJ, &mpi_sbaij), "PetscObjectTypeCompare");
  Mat stored = A_;
  if (mpi_sbaij) check(MatGetDiagonalBlock(A_, &stored), "MatGetDiagonalBlock");
  else if (!seq_sbaij) return;
  PetscInt first;  // this rank's first block row: the diagonal part's rows and columns are local
  check(MatGetOwnershipRange(A_, &first, nullptr), "MatGetOwnershipRange");
  first /= 3;
  // Block CSR of the stored (upper) blocks: the slot of block (r, c) is its index in ja.
  PetscInt rows;
  const PetscInt *ia, *ja;
  PetscBool done;
  check(MatGetRowIJ(stored, 0, PETSC_FALSE, PETSC_TRUE, &rows, &ia, &ja, &done), "MatGetRowIJ");
  if (!done) return;
  auto slot = [&](PetscInt r, PetscInt c) {
    r -= first, c -= first;
    const PetscInt* at = std::lower_bound(ja + ia[r], ja + ia[r + 1], c);
    if (at == ja + ia[r + 1] || *at != c) throw SolveError("a pattern block is missing from the matrix");
    return static_cast<PetscInt>(at - ja);
  };
  diagonal_slot_.resize(n_);
  for (int i = 0; i < n_; ++i) diagonal_slot_[i] = slot(rows_[i], rows_[i]);
  pair_slot_.reserve(pattern.size());
  for (const auto& [i, j] : pattern)
    pair_slot_.push_back(mine(i) && mine(j) ? slot(std::min(rows_[i], rows_[j]), std::max(rows_[i], rows_[j])) : -1);
  check(MatRestoreRowIJ(stored, 0, PETSC_FALSE, PETSC_TRUE, &rows, &ia, &ja, &done), "MatRestoreRowIJ");
  stored_ = stored;
}

bool PetscResistanceSolver::reuse_factor_next() const {
  if (unfactored_) return false;
  if (pc_lag_ > 0) return lag_.since_factor % pc_lag_ != 0;
  // Adaptive: the cost of a cycle of L assemblies on one factor is the factorisation (worth
  // factor_cost CG iterations) plus the extra iterations of its lagged solves, which grow as
  // the configuration drifts from the factored one. The mean cost per assembly falls as long as
  // the last assembly's extra iterations stay below it: reuse while extra·L < cycle cost.
  // Right after a factorisation, the first lagged assembly of the last cycle that tried one
  // predicts whether lagging pays at all (with MUMPS across ranks it often does not); it is
  // tried again after probe_interval cycles (8, doubled after each try that did not pay).
  if (lag_.since_factor == 1)
    return lag_.first_lag_extra < factor_cost() || lag_.cycles_unlagged >= lag_.probe_interval;
  const long extra = extra_iterations();
  return extra * lag_.since_factor < factor_cost() + lag_.lag_iterations + extra;
}

double PetscResistanceSolver::factor_cost() const {
  if (factor_cost_given_) return factor_cost_;
  if (mumps_factor_) return kMumpsFactorCost;
  const double work = factor_work_per_block();
  return single_precision_passes() ? std::max(kSingleFactorCost, kSingleCostPerWork * work)
                                   : std::max(kFactorCost, kCostPerWork * work);
}

void PetscResistanceSolver::keep_factored_matrix() {
  if (pc_lag_ == 1) return;  // every assembly is factorised: nothing to save
  if (factored_) check(MatCopy(A_, factored_, SAME_NONZERO_PATTERN), "MatCopy");
  else check(MatDuplicate(A_, MAT_COPY_VALUES, &factored_), "MatDuplicate");
}

SolverLag PetscResistanceSolver::lag_state() const {
  SolverLag lag;
  lag.counts = lag_;
  if (!reuse_factor_next() || !factored_) return lag;
  PetscInt first, last;
  check(MatGetOwnershipRange(factored_, &first, &last), "MatGetOwnershipRange");
  lag.first_row = first;
  // SBAIJ hands out its stored (upper) rows only after this call.
  if (upper_only_) check(MatGetRowUpperTriangular(factored_), "MatGetRowUpperTriangular");
  lag.row_start.push_back(0);
  for (PetscInt r = first; r < last; ++r) {
    PetscInt nc;
    const PetscInt* cols;
    const PetscScalar* vals;
    check(MatGetRow(factored_, r, &nc, &cols, &vals), "MatGetRow");
    lag.columns.insert(lag.columns.end(), cols, cols + nc);
    lag.values.insert(lag.values.end(), vals, vals + nc);
    check(MatRestoreRow(factored_, r, &nc, &cols, &vals), "MatRestoreRow");
    lag.row_start.push_back(static_cast<std::int64_t>(lag.columns.size()));
  }
  if (upper_only_) check(MatRestoreRowUpperTriangular(factored_), "MatRestoreRowUpperTriangular");
  return lag;
}

void PetscResistanceSolver::apply_lag(const SolverLag& lag) {
  lag_ = lag.counts;
  if (lag.row_start.empty()) return;
  PetscInt first, last;
  check(MatGetOwnershipRange(A_, &first, &last), "MatGetOwnershipRange");
  // The saved rows may be those of every rank: take this rank's.
  const std::int64_t rows = static_cast<std::int64_t>(lag.row_start.size()) - 1;
  if (first < lag.first_row || last > lag.first_row + rows)
    throw SolveError("the saved preconditioner matrix does not fit the restored system");
  std::vector<PetscInt> cols;
  for (PetscInt r = first; r < last; ++r) {
    const std::int64_t b = lag.row_start[r - lag.first_row], e = lag.row_start[r - lag.first_row + 1];
    cols.assign(lag.columns.begin() + b, lag.columns.begin() + e);
    check(MatSetValues(A_, 1, &r, static_cast<PetscInt>(cols.size()), cols.data(), lag.values.data() + b,
                       INSERT_VALUES),
          "MatSetValues");
  }
  check(MatAssemblyBegin(A_, MAT_FINAL_ASSEMBLY), "MatAssemblyBegin");
  check(MatAssemblyEnd(A_, MAT_FINAL_ASSEMBLY), "MatAssemblyEnd");
  // Factorise it now; the next assembly reuses this factor as the original run did.
  check(KSPSetReusePreconditioner(ksp_, PETSC_FALSE), "KSPSetReusePreconditioner");
  check(KSPSetOperators(ksp_, A_, A_), "KSPSetOperators");
  check(KSPSetUp(ksp_), "KSPSetUp");
  keep_factored_matrix();
  unfactored_ = false;
}

void PetscResistanceSolver::add_self(int i, double translation, double rotation) {
  if (values_) {
    PetscScalar* d = values_ + 9 * diagonal_slot_[i];
    d[0] += translation;
    d[4] += translation;
    d[8] += rotation;
    return;
  }
  const PetscScalar d[9] = {translation, 0, 0, 0, translation, 0, 0, 0, rotation};
  check(MatSetValuesBlocked(A_, 1, &rows_[i], 1, &rows_[i], d, ADD_VALUES), "MatSetValuesBlocked");
}

void PetscResistanceSolver::add_pair(int pair, int i, int j, const Mat6& block) {
  if (cross_) cross_->add(pair, i, j, block);
  // Row-major 3×3 blocks of this rank's rows; SBAIJ stores only the upper triangle (block
  // row of the lower global row).
  PetscScalar v[9];
  auto put = [&](int r, int c, int br, int bc) {
    if (!mine(r) || (upper_only_ && rows_[r] > rows_[c])) return;
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) v[3 * a + b] = block(3 * br + a, 3 * bc + b);
    check(MatSetValuesBlocked(A_, 1, &rows_[r], 1, &rows_[c], v, ADD_VALUES), "MatSetValuesBlocked");
  };
  if (values_) {
    // SBAIJ blocks are stored column by column; the diagonal ones in full, of the others the
    // block row of the lower row.
    auto add = [&](PetscInt slot, int br, int bc) {
      PetscScalar* w = values_ + 9 * slot;
      for (int b = 0; b < 3; ++b)
        for (int a = 0; a < 3; ++a) w[a + 3 * b] += block(3 * br + a, 3 * bc + b);
    };
    if (pair < 0 || pair >= static_cast<int>(pair_slot_.size())) throw SolveError("pair outside the assembled pattern");
    if (mine(i)) add(diagonal_slot_[i], 0, 0);
    if (mine(j)) add(diagonal_slot_[j], 1, 1);
    const PetscInt slot = pair_slot_[pair];
    if (slot < 0) {  // a ghost's pair: the off-diagonal part
      put(i, j, 0, 1);
      put(j, i, 1, 0);
    } else if (rows_[i] < rows_[j]) {
      add(slot, 0, 1);
    } else {
      add(slot, 1, 0);
    }
    return;
  }
  put(i, i, 0, 0);
  put(j, j, 1, 1);
  put(i, j, 0, 1);
  put(j, i, 1, 0);
}

void PetscResistanceSolver::end_assembly() {
  if (values_) check(MatSeqSBAIJRestoreArray(stored_, &values_), "MatSeqSBAIJRestoreArray");
  values_ = nullptr;
  check(MatAssemblyBegin(A_, MAT_FINAL_ASSEMBLY), "MatAssemblyBegin");
  check(MatAssemblyEnd(A_, MAT_FINAL_ASSEMBLY), "MatAssemblyEnd");
  // Lagged preconditioner: reuse the factor (fixed -pc_lag, or adaptive); CG corrects the
  // difference.
  const long extra = extra_iterations();
  if (lag_.since_factor == 2) {  // the last assembly was a cycle's first lagged one
    lag_.first_lag_extra = extra;
    // A try that did not pay waits twice as long for the next (with MUMPS across ranks each
    // costs several slow triangular solves); one that paid resets the wait.
    lag_.probe_interval = extra < factor_cost() ? kProbeCycles : std::min(2 * lag_.probe_interval, kMaxProbeCycles);
  }
  lagged_ = reuse_factor_next();
  if (lag_.since_factor == 1) lag_.cycles_unlagged = lagged_ ? 0 : lag_.cycles_unlagged + 1;
  lag_.lag_iterations = lagged_ ? lag_.lag_iterations + extra : 0;
  if (!lagged_) {
    lag_.since_factor = 0;
    ++factorisations_;
  }
  lag_.assembly_iterations = lag_.assembly_solves = 0;
  unfactored_ = false;
  check(KSPSetReusePreconditioner(ksp_, lagged_ ? PETSC_TRUE : PETSC_FALSE), "KSPSetReusePreconditioner");
  check(KSPSetOperators(ksp_, A_, A_), "KSPSetOperators");
  if (!lagged_) keep_factored_matrix();  // the next solve factorises these values
  ++lag_.since_factor;
}

PetscReal PetscResistanceSolver::residual_norm(Vec x, Vec b) {
  PetscReal norm;
  check(MatMult(A_, x, r_), "MatMult");
  check(VecAYPX(r_, -1.0, b), "VecAYPX");
  check(VecNorm(r_, NORM_2, &norm), "VecNorm");
  return norm;
}

KSPConvergedReason PetscResistanceSolver::krylov_solve(const std::vector<double>& x, PetscInt& its,
                                                      PetscReal& residual) {
  PetscReal bnorm = 0, rnorm = 0;
  check(VecNorm(b_, NORM_2, &bnorm), "VecNorm");
  bool warm = !direct_ && x.size() >= static_cast<std::size_t>(3 * n_) && bnorm > 0;
  if (warm) {
    to_vec(x, x_);
    rnorm = residual_norm(x_, b_);
    // Not from a start worse than none (|b − R x| > |b|, e.g. a right-hand side much smaller
    // than the last one), which would cost relative accuracy.
    warm = rnorm <= bnorm;
  }
  KSPConvergedReason reason;
  if (warm && correction_) {
    // CG from x is CG for the correction R d = r = b − R x from zero, with the same iterates,
    // and KSPSolve does not recompute R x; |r − R d| ≤ t |r| with t = tolerance·|b|/|r| is
    // |b − R (x + d)| ≤ tolerance·|b|.
    if (rnorm <= tolerance_ * bnorm) {  // the start already meets the tolerance
      its = 0;
      residual = rnorm;
      return KSP_CONVERGED_RTOL;
    }
    check(KSPSetTolerances(ksp_, tolerance_ * bnorm / rnorm, PETSC_DEFAULT, PETSC_DEFAULT, PETSC_DEFAULT),
          "KSPSetTolerances");
    check(KSPSolve(ksp_, r_, d_), "KSPSolve");
    check(VecAXPY(x_, 1.0, d_), "VecAXPY");
  } else {
    if (!warm) check(VecSet(x_, 0.0), "VecSet");
    check(KSPSetTolerances(ksp_, tolerance_, PETSC_DEFAULT, PETSC_DEFAULT, PETSC_DEFAULT), "KSPSetTolerances");
    check(KSPSolve(ksp_, b_, x_), "KSPSolve");
  }
  check(KSPGetConvergedReason(ksp_, &reason), "KSPGetConvergedReason");
  check(KSPGetIterationNumber(ksp_, &its), "KSPGetIterationNumber");
  check(KSPGetResidualNorm(ksp_, &residual), "KSPGetResidualNorm");
  return reason;
}

SolveStats PetscResistanceSolver::solve(const std::vector<double>& rhs, std::vector<double>& x,
                                        const char* what) {
  to_vec(rhs, b_);
  PetscInt its;
  SolveStats st;
  KSPConvergedReason reason = krylov_solve(x, its, st.residual);
  if (reason < 0 && lagged_) {
    // The lagged factor was not good enough: refactorise now and solve again.
    lagged_ = false;
    lag_.since_factor = 1;
    lag_.lag_iterations = 0;
    ++factorisations_;
    check(KSPSetReusePreconditioner(ksp_, PETSC_FALSE), "KSPSetReusePreconditioner");
    check(KSPSetOperators(ksp_, A_, A_), "KSPSetOperators");
    keep_factored_matrix();
    reason = krylov_solve(x, its, st.residual);
  }
  st.iterations = static_cast<int>(its);
  count_solve(its);
  if (reason < 0)
    throw SolveError(std::string("the ") + what + " solve failed: KSP reason " +
                     KSPConvergedReasons[reason] + " after " + std::to_string(its) +
                     " iterations, residual " + std::to_string(st.residual) +
                     (factor_failure().empty() ? "" : ": " + factor_failure()));
  from_vec(x_, x);
  return st;
}

std::pair<SolveStats, SolveStats> PetscResistanceSolver::solve_two(const std::vector<double>& rhs1,
                                                                   std::vector<double>& x1, const char* what1,
                                                                   const std::vector<double>& rhs2,
                                                                   std::vector<double>& x2, const char* what2) {
  if (!factor_pc_) return ResistanceSolver::solve_two(rhs1, x1, what1, rhs2, x2, what2);
  if (lagged_) {
    if (correction_) {
      std::pair<SolveStats, SolveStats> st;
      if (lockstep_cg(rhs1, x1, rhs2, x2, st)) return st;
    }
    return ResistanceSolver::solve_two(rhs1, x1, what1, rhs2, x2, what2);  // refactorises if need be
  }
  // A fresh factor solves exactly (CG would stop after its first iteration): both systems in
  // one application of it, no warm start needed. KSPSetUp factorises.
  const std::vector<double>* rhs[2] = {&rhs1, &rhs2};
  std::vector<double>* x[2] = {&x1, &x2};
  const char* what[2] = {what1, what2};
  Vec column;
  for (PetscInt k = 0; k < 2; ++k) {
    check(MatDenseGetColumnVecWrite(rhs_two_, k, &column), "MatDenseGetColumnVecWrite");
    to_vec(*rhs[k], column);
    check(MatDenseRestoreColumnVecWrite(rhs_two_, k, &column), "MatDenseRestoreColumnVecWrite");
  }
  check(KSPSetUp(ksp_), "KSPSetUp");
  PC pc;
  check(KSPGetPC(ksp_, &pc), "KSPGetPC");
  PCFailedReason failed;
  check(PCGetFailedReason(pc, &failed), "PCGetFailedReason");
  if (failed != PC_NOERROR)
    throw SolveError(std::string("the factorisation for the ") + what1 + " and " + what2 +
                     " solves failed: " + PCFailedReasons[failed] +
                     (factor_failure().empty() ? "" : ": " + factor_failure()));
  check(PCMatApply(pc, rhs_two_, x_two_), "PCMatApply");
  SolveStats st[2];
  Vec rhs_column;
  for (PetscInt k = 0; k < 2; ++k) {
    // The true residual, as the Krylov solves report it.
    PetscReal bnorm;
    check(MatDenseGetColumnVecRead(x_two_, k, &column), "MatDenseGetColumnVecRead");
    check(MatDenseGetColumnVecRead(rhs_two_, k, &rhs_column), "MatDenseGetColumnVecRead");
    st[k].residual = residual_norm(column, rhs_column);
    check(VecNorm(rhs_column, NORM_2, &bnorm), "VecNorm");
    from_vec(column, *x[k]);
    check(MatDenseRestoreColumnVecRead(rhs_two_, k, &rhs_column), "MatDenseRestoreColumnVecRead");
    check(MatDenseRestoreColumnVecRead(x_two_, k, &column), "MatDenseRestoreColumnVecRead");
    if (!std::isfinite(st[k].residual))
      throw SolveError(std::string("the ") + what[k] + " solve failed: residual " + std::to_string(st[k].residual));
    if (st[k].residual > tolerance_ * bnorm) {
      // An approximate factor (MUMPS's block low-rank compression, a shifted pivot): CG from
      // its solution, as from any warm start.
      const SolveStats more = solve(*rhs[k], *x[k], what[k]);
      st[k] = {more.iterations + 1, more.residual};
      continue;
    }
    st[k].iterations = 1;  // one application of the factor
    count_solve(1);
  }
  return {st[0], st[1]};
}

// The lockstep CG's products and preconditioner, on its interleaved vectors. The products work
// on them in place wherever both columns fuse (the block Cholesky's SBAIJ storage on one rank,
// CrossRankProduct across ranks), and so do the block Cholesky's passes and the subdomain
// Cholesky's solves of both columns; otherwise the columns go through PETSc vectors
// (PCMatApply for both columns, PCApply for one, MatMult for a full-storage matrix).
class PetscResistanceSolver::LockstepOperator : public TwoColumnOperator {
 public:
  explicit LockstepOperator(PetscResistanceSolver& s) : s_(s) {}
  void multiply(const double* p, double* w, const bool use[2]) override {
    if (s_.fuses_products()) return s_.multiply_interleaved(p, w);  // both columns
    for (int c = 0; c < 2; ++c) {  // a full-storage matrix (-mat_type): PETSc's product, column by column
      if (!use[c]) continue;
      column_to_vec(p, c, s_.lock_[0][c]);
      check(MatMult(s_.A_, s_.lock_[0][c], s_.lock_[1][c]), "MatMult");
      vec_to_column(s_.lock_[1][c], c, w);
    }
  }
  void precondition(const double* r, double* z, const bool use[2]) override {
    const std::size_t unknowns = 3 * static_cast<std::size_t>(s_.n_);
    if (s_.block_) {
      if (use[0] && use[1]) {
        std::copy(r, r + 2 * unknowns, z);
        return s_.block_->solve(z, 2, kSingle);
      }
      const int c = use[0] ? 0 : 1;
      for (std::size_t u = 0; u < unknowns; ++u) z[2 * u + c] = r[2 * u + c];
      return s_.block_->solve_one_of_two(z, c, kSingle);
    }
    if (s_.subdomain_in_use()) {
      if (use[0] && use[1]) return s_.subdomain_->solve_interleaved(r, z, kSingle);
      return s_.subdomain_->solve_one_of_two(r, z, use[0] ? 0 : 1, kSingle);
    }
    PC pc;
    check(KSPGetPC(s_.ksp_, &pc), "KSPGetPC");
    if (use[0] && use[1]) {
      Vec column;
      for (PetscInt c = 0; c < 2; ++c) {
        check(MatDenseGetColumnVecWrite(s_.rhs_two_, c, &column), "MatDenseGetColumnVecWrite");
        column_to_vec(r, static_cast<int>(c), column);
        check(MatDenseRestoreColumnVecWrite(s_.rhs_two_, c, &column), "MatDenseRestoreColumnVecWrite");
      }
      check(PCMatApply(pc, s_.rhs_two_, s_.x_two_), "PCMatApply");
      for (PetscInt c = 0; c < 2; ++c) {
        check(MatDenseGetColumnVecRead(s_.x_two_, c, &column), "MatDenseGetColumnVecRead");
        vec_to_column(column, static_cast<int>(c), z);
        check(MatDenseRestoreColumnVecRead(s_.x_two_, c, &column), "MatDenseRestoreColumnVecRead");
      }
      return;
    }
    const int c = use[0] ? 0 : 1;
    column_to_vec(r, c, s_.lock_[0][c]);
    check(PCApply(pc, s_.lock_[0][c], s_.lock_[1][c]), "PCApply");
    vec_to_column(s_.lock_[1][c], c, z);
  }

 private:
  PetscResistanceSolver& s_;
  static constexpr BlockCholesky::Precision kSingle = BlockCholesky::Precision::single;  // where a copy is kept
};

void PetscResistanceSolver::interleave(const std::vector<double>* const in[2], std::vector<double>& out) const {
  out.resize(6 * static_cast<std::size_t>(n_));
  for (int c = 0; c < 2; ++c) {
    if (in[c] && in[c]->size() < 3 * static_cast<std::size_t>(n_)) throw SolveError("vector shorter than the system");
    const double* a = in[c] ? in[c]->data() : nullptr;
    for (int i = 0; i < n_; ++i) {
      const std::size_t block = position_.empty() ? i : position_[i];
      for (int e = 0; e < 3; ++e) out[2 * (3 * block + e) + c] = a ? a[3 * i + e] : 0.0;
    }
  }
}

void PetscResistanceSolver::deinterleave(const std::vector<double>& in, std::vector<double>* const out[2]) const {
  for (int c = 0; c < 2; ++c) {
    if (out[c]->size() < 3 * static_cast<std::size_t>(n_)) out[c]->resize(3 * static_cast<std::size_t>(n_));
    double* a = out[c]->data();  // beyond 3 n_: the ghosts' entries, left to the caller
    for (int i = 0; i < n_; ++i) {
      const std::size_t block = position_.empty() ? i : position_[i];
      for (int e = 0; e < 3; ++e) a[3 * i + e] = in[2 * (3 * block + e) + c];
    }
  }
}

bool PetscResistanceSolver::lockstep_cg(const std::vector<double>& rhs1, std::vector<double>& x1,
                                        const std::vector<double>& rhs2, std::vector<double>& x2,
                                        std::pair<SolveStats, SolveStats>& st) {
  create_lockstep_vectors();
  const std::vector<double>* rhs[2] = {&rhs1, &rhs2};
  std::vector<double>* x[2] = {&x1, &x2};
  const bool warm[2] = {x1.size() >= static_cast<std::size_t>(3 * n_), x2.size() >= static_cast<std::size_t>(3 * n_)};
  const std::vector<double>* start[2] = {warm[0] ? &x1 : nullptr, warm[1] ? &x2 : nullptr};
  interleave(rhs, lock_rhs_);
  interleave(start, lock_x_);
  PetscInt max_its;
  check(KSPGetTolerances(ksp_, nullptr, nullptr, nullptr, &max_its), "KSPGetTolerances");
  LockstepOperator op(*this);
  const LockstepResult result = lockstep_.solve(comm_, 3 * static_cast<std::size_t>(n_), lock_rhs_.data(),
                                                lock_x_.data(), warm, tolerance_, static_cast<int>(max_its), op);
  ++(result.converged ? lockstep_counts_.solved : lockstep_counts_.failed);
  if (!result.converged) return false;
  deinterleave(lock_x_, x);
  SolveStats out[2];
  for (int k = 0; k < 2; ++k) {
    out[k] = {result.iterations[k], result.residual[k]};
    count_solve(result.iterations[k]);
  }
  st = {out[0], out[1]};
  return true;
}

bool PetscResistanceSolver::subdomain_in_use() const {
  return subdomain_ && distributed_is_mumps_ && !*distributed_is_mumps_;
}

template <class R, class F>
R PetscResistanceSolver::of_own_cholesky(F f, R otherwise) const {
  if (block_) return f(*block_);
  if (subdomain_in_use()) return f(*subdomain_);
  return otherwise;
}

long PetscResistanceSolver::supernode_rows() const {
  return of_own_cholesky([](const auto& c) -> long { return c.supernode_rows(); }, 0L);
}

long PetscResistanceSolver::factor_blocks() const {
  return of_own_cholesky([](const auto& c) { return c.factor_blocks(); }, 0L);
}

double PetscResistanceSolver::factor_work_per_block() const {
  return of_own_cholesky([](const auto& c) { return c.factor_work_per_block(); }, 0.0);
}

bool PetscResistanceSolver::single_precision_passes() const {
  return of_own_cholesky([](const auto& c) { return c.has_single_precision(); }, false);
}

void PetscResistanceSolver::choose_distributed_factor(const std::vector<PairIndex>& pattern) {
  // The separator (as SubdomainCholesky takes it): particles coupled to a lower rank's.
  std::vector<char> in_separator(n_, 0);
  for (const auto& [i, j] : pattern)
    for (int k : {i, j}) {
      const int other = k == i ? j : i;
      if (mine(k) && !mine(other) && rows_[other] < rows_[k]) in_separator[k] = 1;
    }
  long unknowns = 3 * static_cast<long>(std::count(in_separator.begin(), in_separator.end(), 1));
  MPI_Allreduce(MPI_IN_PLACE, &unknowns, 1, MPI_LONG, MPI_SUM, comm_);
  separator_unknowns_ = unknowns;
  const bool mumps = mumps_ && unknowns > max_separator_;
  if (distributed_is_mumps_ && *distributed_is_mumps_ == mumps) return;
  PC pc;
  check(KSPGetPC(ksp_, &pc), "KSPGetPC");
  if (mumps) use_mumps_cholesky(pc, mumps_.get());
  else use_subdomain_cholesky(pc, subdomain_.get());
  distributed_is_mumps_ = mumps;
  mumps_factor_ = mumps;
}

bool PetscResistanceSolver::uses_mumps() const { return mumps_ && (!subdomain_ || distributed_is_mumps_.value_or(false)); }

std::string PetscResistanceSolver::factor_failure() const {
  return uses_mumps() ? mumps_->failure() : subdomain_ ? subdomain_->failure() : block_ ? block_->failure() : std::string();
}

std::string PetscResistanceSolver::description() const {
  KSPType ksp_type;
  check(KSPGetType(ksp_, &ksp_type), "KSPGetType");
  PC pc;
  check(KSPGetPC(ksp_, &pc), "KSPGetPC");
  std::string pc_name;
  if (mumps_ || block_ || subdomain_) {
    pc_name = uses_mumps() ? kMumpsCholeskyName : subdomain_ ? kSubdomainCholeskyName : kBlockCholeskyName;
  } else {
    PCType pc_type;
    check(PCGetType(pc, &pc_type), "PCGetType");
    pc_name = pc_type;
    MatSolverType package = nullptr;
    if (factor_pc_) check(PCFactorGetMatSolverType(pc, &package), "PCFactorGetMatSolverType");
    // PETSc's own factorisation keeps the matrix's (nested-dissection) order; the packages reorder.
    if (package)
      pc_name += std::string(" (") + package +
                 (std::strcmp(package, MATSOLVERPETSC) == 0 && reorder_ ? ", nested-dissection order)" : ")");
  }
  const std::string lag = direct_ ? "" : pc_lag_ == 0 ? ", adaptive lag" : ", lag " + std::to_string(pc_lag_);
  return std::string(ksp_type) + " + " + pc_name + lag;
}

void PetscResistanceSolver::set_relative_tolerance(double rtol, double looser) {
  tolerance_ = std::max(rtol, std::max(looser, 1.0) * rtol_);
}

void PetscResistanceSolver::multiply(const std::vector<double>& x, std::vector<double>& y) {
  to_vec(x, x_);
  check(MatMult(A_, x_, b_), "MatMult");
  from_vec(b_, y);
}

bool PetscResistanceSolver::fuses_products() const { return block_ || cross_; }

void PetscResistanceSolver::multiply_interleaved(const double* x, double* y) {
  if (block_) multiply_symmetric_blocks(A_, x, y);
  else if (cross_) cross_->multiply(A_, x, y);
  else throw SolveError("two-column product: not available with this matrix type");
}

void PetscResistanceSolver::multiply(const std::vector<double>* const x[2], std::vector<double>* const y[2]) {
  if (fuses_products()) {
    interleave(x, product_in_);
    product_out_.resize(product_in_.size());
    multiply_interleaved(product_in_.data(), product_out_.data());
    return deinterleave(product_out_, y);
  }
  for (int k = 0; k < 2; ++k) multiply(*x[k], *y[k]);
}

namespace {

PetscLogStage stage_ids[kStageCount];

void petsc_stage(Stage s, bool begin) {
  if (begin) PetscLogStagePush(stage_ids[static_cast<int>(s)]);
  else PetscLogStagePop();
}

}  // namespace

void install_petsc_stage_hook() {
  static bool registered = false;
  if (!registered) {
    for (int k = 0; k < kStageCount; ++k)
      PetscLogStageRegister(stage_name(static_cast<Stage>(k)), &stage_ids[k]);
    registered = true;
  }
  set_stage_hook(petsc_stage);
}

void set_stage_logging(bool active) {
  install_petsc_stage_hook();
  for (int k = 0; k < kStageCount; ++k)
    check(PetscLogStageSetActive(stage_ids[k], active ? PETSC_TRUE : PETSC_FALSE), "PetscLogStageSetActive");
}

}  // namespace thicken
