#include "thicken/petsc_solver.hpp"
#include "block_cholesky.hpp"
#include "cross_rank_product.hpp"
#include "lag_policy.hpp"
#include "lockstep_cg.hpp"
#include "mumps_cholesky.hpp"
#include "ordering.hpp"
#include "petsc_check.hpp"
#include "separator_tree.hpp"
#include "thicken/stages.hpp"
#include "thicken_pc.hpp"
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
  THICKEN_PETSC_CALL(VecGetArray(v, &a));
  if (position_.empty()) std::memcpy(a, in.data(), 3 * n_ * sizeof(double));
  else
    for (int i = 0; i < n_; ++i) std::memcpy(a + 3 * position_[i], in.data() + 3 * i, 3 * sizeof(double));
  THICKEN_PETSC_CALL(VecRestoreArray(v, &a));
}

void PetscResistanceSolver::from_vec(Vec v, std::vector<double>& out) const {
  const PetscScalar* a;
  THICKEN_PETSC_CALL(VecGetArrayRead(v, &a));
  if (out.size() < static_cast<std::size_t>(3 * n_)) out.resize(3 * n_);
  if (position_.empty()) std::copy(a, a + 3 * n_, out.begin());
  else
    for (int i = 0; i < n_; ++i) std::copy(a + 3 * position_[i], a + 3 * position_[i] + 3, out.begin() + 3 * i);
  THICKEN_PETSC_CALL(VecRestoreArrayRead(v, &a));
}

namespace {

// Column c of the interleaved a (unknown u of column c at [2u + c]) into v (this rank's
// entries), and back.
void column_to_vec(const double* a, int c, Vec v) {
  PetscInt size;
  PetscScalar* out;
  THICKEN_PETSC_CALL(VecGetLocalSize(v, &size));
  THICKEN_PETSC_CALL(VecGetArrayWrite(v, &out));
  for (PetscInt u = 0; u < size; ++u) out[u] = a[2 * u + c];
  THICKEN_PETSC_CALL(VecRestoreArrayWrite(v, &out));
}

void vec_to_column(Vec v, int c, double* a) {
  PetscInt size;
  const PetscScalar* in;
  THICKEN_PETSC_CALL(VecGetLocalSize(v, &size));
  THICKEN_PETSC_CALL(VecGetArrayRead(v, &in));
  for (PetscInt u = 0; u < size; ++u) a[2 * u + c] = in[u];
  THICKEN_PETSC_CALL(VecRestoreArrayRead(v, &in));
}

// Whether the matrix is to be SBAIJ (the default; -mat_type may name another type).
bool sbaij_requested() {
  char mat_type[64] = "";
  PetscBool type_given = PETSC_FALSE;
  THICKEN_PETSC_CALL(PetscOptionsGetString(nullptr, nullptr, "-mat_type", mat_type, sizeof mat_type, &type_given));
  return !type_given || std::strcmp(mat_type, MATSBAIJ) == 0 || std::strcmp(mat_type, MATSEQSBAIJ) == 0;
}

}  // namespace

PetscResistanceSolver::PetscResistanceSolver(MPI_Comm comm, int pc_lag, double factor_cost)
    : comm_(comm),
      policy_(std::make_unique<LagPolicy>(pc_lag, factor_cost,
                                          [this] {
                                            return LagPolicy::default_factor_cost(
                                                own_ ? own_->uses_mumps() : petsc_mumps_, single_precision_passes(),
                                                factor_work_per_block());
                                          })),
      lockstep_(std::make_unique<LockstepCG>()) {
  register_thicken_pc();
  THICKEN_PETSC_CALL(KSPCreate(comm_, &ksp_));
  // An exception below (a refused option) leaves no destructor to run: the KSP goes with it.
  struct KspGuard {
    KSP* ksp;
    ~KspGuard() {
      if (ksp) KSPDestroy(ksp);
    }
  } guard{&ksp_};
  THICKEN_PETSC_CALL(KSPSetType(ksp_, KSPCG));
  choose_pc();
  // No divergence test: a warm start from a much larger previous solution is legitimate.
  // Relative tolerance 10⁻⁷ of the true residual |b − R x| (not CG's preconditioned norm,
  // which with a lagged factor takes twice the iterations for the same solution): its error
  // on γ(t) is 10⁻⁴ of the time-step error (scripts/accuracy-check, docs/performance.md).
  THICKEN_PETSC_CALL(KSPSetTolerances(ksp_, 1e-7, 1e-30, 1e300, 500));
  THICKEN_PETSC_CALL(KSPSetFromOptions(ksp_));  // the thicken PC reads its -pc_thicken_* options
  THICKEN_PETSC_CALL(KSPGetTolerances(ksp_, &rtol_, nullptr, nullptr, nullptr));
  PC pc;
  THICKEN_PETSC_CALL(KSPGetPC(ksp_, &pc));
  int size = 1;
  MPI_Comm_size(comm_, &size);
  own_ = thicken_pc(pc);  // the default, or -pc_type thicken
  if (own_) {
    own_->check_options();
    using Kernel = ThickenPC::Kernel;
    const Kernel kernel = size == 1 ? Kernel::block : sbaij_requested() ? Kernel::subdomain : Kernel::mumps;
    own_->use(kernel, kernel == Kernel::subdomain && mumps_cholesky_available());
  }
  reorder_ = size == 1;  // across ranks the order is the decomposition's (MUMPS takes ours as PERM_IN)
  PetscBool factor_pc = own_ ? PETSC_TRUE : PETSC_FALSE;
  if (!factor_pc) THICKEN_PETSC_CALL(PetscObjectTypeCompareAny((PetscObject)pc, &factor_pc, PCCHOLESKY, PCLU, ""));
  factor_pc_ = factor_pc;
  MatSolverType solver_type = nullptr;
  if (factor_pc && !own_) THICKEN_PETSC_CALL(PCFactorGetMatSolverType(pc, &solver_type));
  petsc_mumps_ = solver_type && std::strcmp(solver_type, MATSOLVERMUMPS) == 0;
  tolerance_ = rtol_;
  KSPType type;
  THICKEN_PETSC_CALL(KSPGetType(ksp_, &type));
  direct_ = std::strcmp(type, KSPPREONLY) == 0;
  if (direct_) policy_->set_lag(1);  // no Krylov correction: a lagged factor would be wrong
  PetscBool norm_given = PETSC_FALSE;
  THICKEN_PETSC_CALL(PetscOptionsHasName(nullptr, nullptr, "-ksp_norm_type", &norm_given));
  if (std::strcmp(type, KSPCG) == 0 && !norm_given) THICKEN_PETSC_CALL(KSPSetNormType(ksp_, KSP_NORM_UNPRECONDITIONED));
  KSPNormType norm;
  THICKEN_PETSC_CALL(KSPGetNormType(ksp_, &norm));
  // Warm start from the previous solution, except for a pure direct solve. With the true
  // residual as the stopping norm it is solved for as a correction from zero (krylov_solve);
  // otherwise KSP starts from it.
  correction_ = !direct_ && norm == KSP_NORM_UNPRECONDITIONED;
  THICKEN_PETSC_CALL(KSPSetInitialGuessNonzero(ksp_, direct_ || correction_ ? PETSC_FALSE : PETSC_TRUE));
  // The lockstep CG's passes over a factor of at least -pc_thicken_single_precision_blocks
  // strictly lower blocks read its single-precision copy (BlockCholesky::Precision); a fresh
  // factor's own solve stays in double. Never without a Krylov method to correct it.
  if (own_) {
    if (direct_) own_->disable_single_precision();
    own_->set_lag_text(direct_ ? "" : policy_->adaptive() ? "adaptive lag" : "lag " + std::to_string(policy_->lag()));
  }
  PetscBool view = PETSC_FALSE;
  THICKEN_PETSC_CALL(PetscOptionsHasName(nullptr, nullptr, "-ksp_view", &view));
  view_ = view;
  install_petsc_stage_hook();
  guard.ksp = nullptr;
}

// Unless the options name a preconditioner or a factorisation package (or, on one rank, an
// ordering or a matrix type other than SBAIJ, which the block Cholesky reads): the thicken PC
// (thicken_pc.hpp). On one rank its block Cholesky (faster than PETSc's factorisation of the
// same matrix and than MUMPS at every size measured, docs/performance.md, "Measurements behind
// the code"); across ranks the subdomain Cholesky (each rank's interior by the block
// Cholesky, the separator by the separator tree) while its largest front has at most
// -pc_thicken_max_separator unknowns, else MUMPS, called directly to factorise in our
// nested-dissection order (its own,
// PORD or AMF without METIS, cost 19–22 % more flops; -pc_factor_mat_solver_type mumps is
// PETSc's interface). The -mat_mumps_* options apply to both MUMPS routes. Otherwise PETSc's
// Cholesky, which the options then configure.
void PetscResistanceSolver::choose_pc() {
  int size = 1;
  MPI_Comm_size(comm_, &size);
  PC pc;
  THICKEN_PETSC_CALL(KSPGetPC(ksp_, &pc));
  PetscBool pc_given = PETSC_FALSE, package_given = PETSC_FALSE, ordering_given = PETSC_FALSE;
  THICKEN_PETSC_CALL(PetscOptionsHasName(nullptr, nullptr, "-pc_type", &pc_given));
  THICKEN_PETSC_CALL(PetscOptionsHasName(nullptr, nullptr, "-pc_factor_mat_solver_type", &package_given));
  THICKEN_PETSC_CALL(PetscOptionsHasName(nullptr, nullptr, "-pc_factor_mat_ordering_type", &ordering_given));
  const bool sbaij = sbaij_requested();
  const bool own =
      !pc_given && !package_given && (size == 1 ? sbaij && !ordering_given : sbaij || mumps_cholesky_available());
  if (own) {
    THICKEN_PETSC_CALL(PCSetType(pc, kThickenPC));
    return;
  }
  THICKEN_PETSC_CALL(PCSetType(pc, PCCHOLESKY));
  if (size == 1) {
    // For -pc_factor_mat_solver_type petsc: SBAIJ is factorised in its own order, and the
    // particles are numbered by nested dissection.
    THICKEN_PETSC_CALL(PCFactorSetMatSolverType(pc, MATSOLVERPETSC));
    THICKEN_PETSC_CALL(PCFactorSetMatOrderingType(pc, MATORDERINGNATURAL));
  } else {
    THICKEN_PETSC_CALL(PCFactorSetMatSolverType(pc, MATSOLVERMUMPS));
  }
}

PetscResistanceSolver::~PetscResistanceSolver() {
  KSPDestroy(&ksp_);
  destroy_operators();
}

void PetscResistanceSolver::destroy_operators() {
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
      for (Vec& v : side) THICKEN_PETSC_CALL(VecDuplicate(b_, &v));
}

void PetscResistanceSolver::destroy_lockstep_vectors() {
  for (auto& side : lock_)
    for (Vec& v : side) VecDestroy(&v);
}

// One function on purpose: the matrix of a new pattern is created, preallocated, fixed with
// explicit zero blocks and handed to KSP and the PC in the order PETSc requires of them.
void PetscResistanceSolver::create_matrix(int n, const std::vector<PairIndex>& pattern) {
  // Migration changes this rank's share of the rows: KSP cannot take operators of another
  // local size without a reset (which keeps its type and options; collective, so every rank
  // resets when one must).
  int resize = A_ && n != n_ ? 1 : 0;
  MPI_Allreduce(MPI_IN_PLACE, &resize, 1, MPI_INT, MPI_MAX, comm_);
  if (resize) THICKEN_PETSC_CALL(KSPReset(ksp_));
  destroy_operators();
  n_ = n;
  if (own_) {
    own_->forget_pattern();
    if (own_->distributed()) choose_distributed_factor(pattern);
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
  THICKEN_PETSC_CALL(MatCreate(comm_, &A_));
  THICKEN_PETSC_CALL(MatSetSizes(A_, 3 * n, 3 * n, PETSC_DETERMINE, PETSC_DETERMINE));
  THICKEN_PETSC_CALL(MatSetType(A_, MATSBAIJ));
  THICKEN_PETSC_CALL(MatSetBlockSize(A_, 3));
  THICKEN_PETSC_CALL(MatSetFromOptions(A_));  // -mat_type aij|baij for CHOLMOD, GAMG, ...
  PetscBool sym = PETSC_FALSE;
  THICKEN_PETSC_CALL(PetscObjectTypeCompareAny((PetscObject)A_, &sym, MATSBAIJ, MATSEQSBAIJ, MATMPISBAIJ, ""));
  upper_only_ = sym;
  if (upper_only_) {
    THICKEN_PETSC_CALL(MatSeqSBAIJSetPreallocation(A_, 3, 0, d_upper.data()));
    THICKEN_PETSC_CALL(MatMPISBAIJSetPreallocation(A_, 3, 0, d_upper.data(), 0, o_upper.data()));
    THICKEN_PETSC_CALL(MatSetOption(A_, MAT_IGNORE_LOWER_TRIANGULAR, PETSC_TRUE));
  } else {
    std::vector<PetscInt> d_scalar(3 * n), o_scalar(3 * n);
    for (int k = 0; k < 3 * n; ++k) d_scalar[k] = 3 * d_full[k / 3], o_scalar[k] = 3 * o_full[k / 3];
    THICKEN_PETSC_CALL(MatSeqBAIJSetPreallocation(A_, 3, 0, d_full.data()));
    THICKEN_PETSC_CALL(MatMPIBAIJSetPreallocation(A_, 3, 0, d_full.data(), 0, o_full.data()));
    THICKEN_PETSC_CALL(MatSeqAIJSetPreallocation(A_, 0, d_scalar.data()));
    THICKEN_PETSC_CALL(MatMPIAIJSetPreallocation(A_, 0, d_scalar.data(), 0, o_scalar.data()));
    THICKEN_PETSC_CALL(MatSetOption(A_, MAT_SYMMETRIC, PETSC_TRUE));
  }
  // Every rank sets only its own rows: nothing to communicate at assembly.
  THICKEN_PETSC_CALL(MatSetOption(A_, MAT_NO_OFF_PROC_ENTRIES, PETSC_TRUE));
  // Fix the pattern with explicit zero blocks, so pairs entering the lubrication range later
  // reuse it (and the symbolic factorisation).
  const PetscScalar zero[9] = {0};
  for (int i = 0; i < n; ++i)
    THICKEN_PETSC_CALL(MatSetValuesBlocked(A_, 1, &rows_[i], 1, &rows_[i], zero, INSERT_VALUES));
  for (const auto& [i, j] : pattern)
    for (int k : {i, j}) {
      const int other = k == i ? j : i;
      if (mine(k) && (!upper_only_ || rows_[k] < rows_[other]))
        THICKEN_PETSC_CALL(MatSetValuesBlocked(A_, 1, &rows_[k], 1, &rows_[other], zero, INSERT_VALUES));
    }
  THICKEN_PETSC_CALL(MatAssemblyBegin(A_, MAT_FINAL_ASSEMBLY));
  THICKEN_PETSC_CALL(MatAssemblyEnd(A_, MAT_FINAL_ASSEMBLY));
  THICKEN_PETSC_CALL(MatSetOption(A_, MAT_NEW_NONZERO_LOCATION_ERR, PETSC_TRUE));
  int ranks = 1;
  MPI_Comm_size(comm_, &ranks);
  block_product_ = ranks == 1 && upper_only_ && own_ && own_->kernel() == ThickenPC::Kernel::block;
  if (block_product_) {  // one rank, SBAIJ: its products (KSP's, residuals) by the block Cholesky's kernel
    PetscErrorCode (*product)(Mat, Vec, Vec) = multiply_symmetric_blocks;
    THICKEN_PETSC_CALL(MatSetOperation(A_, MATOP_MULT, reinterpret_cast<void (*)(void)>(product)));
  }
  find_block_slots(pattern);
  THICKEN_PETSC_CALL(MatCreateVecs(A_, &x_, &b_));
  cross_.reset();
  if (ranks > 1 && upper_only_) {
    // The fused product needs owned particle k at local block k of the vectors.
    PetscInt first;
    THICKEN_PETSC_CALL(MatGetOwnershipRange(A_, &first, nullptr));
    bool in_order = true;
    for (int k = 0; k < n && in_order; ++k) in_order = rows_[k] == first / 3 + k;
    if (in_order) {
      cross_ = std::make_unique<CrossRankProduct>();
      cross_->create(b_, n, rows_, pattern);
    }
  }
  THICKEN_PETSC_CALL(VecDuplicate(b_, &r_));
  THICKEN_PETSC_CALL(VecDuplicate(b_, &d_));
  THICKEN_PETSC_CALL(MatCreateDense(comm_, 3 * n, PETSC_DECIDE, PETSC_DETERMINE, 2, nullptr, &rhs_two_));
  THICKEN_PETSC_CALL(MatDuplicate(rhs_two_, MAT_DO_NOT_COPY_VALUES, &x_two_));
  policy_->new_pattern();  // a new pattern is always factorised afresh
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
  THICKEN_PETSC_CALL(MatZeroEntries(A_));
  if (cross_) cross_->zero();
  if (!diagonal_slot_.empty()) THICKEN_PETSC_CALL(MatSeqSBAIJGetArray(stored_, &values_));
}

void PetscResistanceSolver::find_block_slots(const std::vector<PairIndex>& pattern) {
  diagonal_slot_.clear();
  pair_slot_.clear();
  stored_ = nullptr;
  PetscBool seq_sbaij = PETSC_FALSE, mpi_sbaij = PETSC_FALSE;
  THICKEN_PETSC_CALL(PetscObjectTypeCompare((PetscObject)A_, MATSEQSBAIJ, &seq_sbaij));
  THICKEN_PETSC_CALL(PetscObjectTypeCompare((PetscObject)A_, MATMPISBAIJ, &mpi_sbaij));
  Mat stored = A_;
  if (mpi_sbaij)
    THICKEN_PETSC_CALL(MatGetDiagonalBlock(A_, &stored));
  else if (!seq_sbaij) return;
  PetscInt first;  // this rank's first block row: the diagonal part's rows and columns are local
  THICKEN_PETSC_CALL(MatGetOwnershipRange(A_, &first, nullptr));
  first /= 3;
  // Block CSR of the stored (upper) blocks: the slot of block (r, c) is its index in ja.
  PetscInt rows;
  const PetscInt *ia, *ja;
  PetscBool done;
  THICKEN_PETSC_CALL(MatGetRowIJ(stored, 0, PETSC_FALSE, PETSC_TRUE, &rows, &ia, &ja, &done));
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
  THICKEN_PETSC_CALL(MatRestoreRowIJ(stored, 0, PETSC_FALSE, PETSC_TRUE, &rows, &ia, &ja, &done));
  stored_ = stored;
}

double PetscResistanceSolver::factor_cost() const { return policy_->factor_cost(); }
bool PetscResistanceSolver::adaptive_lag() const { return policy_->adaptive(); }
long PetscResistanceSolver::factorisations() const { return policy_->factorisations(); }

void PetscResistanceSolver::keep_factored_matrix() {
  if (!policy_->keeps_factored_matrix()) return;  // every assembly is factorised: nothing to save
  if (factored_)
    THICKEN_PETSC_CALL(MatCopy(A_, factored_, SAME_NONZERO_PATTERN));
  else
    THICKEN_PETSC_CALL(MatDuplicate(A_, MAT_COPY_VALUES, &factored_));
}

SolverLag PetscResistanceSolver::lag_state() const {
  SolverLag lag;
  lag.counts = policy_->counts();
  if (!policy_->reuse_next() || !factored_) return lag;
  PetscInt first, last;
  THICKEN_PETSC_CALL(MatGetOwnershipRange(factored_, &first, &last));
  lag.first_row = first;
  // SBAIJ hands out its stored (upper) rows only after this call.
  if (upper_only_) THICKEN_PETSC_CALL(MatGetRowUpperTriangular(factored_));
  lag.row_start.push_back(0);
  for (PetscInt r = first; r < last; ++r) {
    PetscInt nc;
    const PetscInt* cols;
    const PetscScalar* vals;
    THICKEN_PETSC_CALL(MatGetRow(factored_, r, &nc, &cols, &vals));
    lag.columns.insert(lag.columns.end(), cols, cols + nc);
    lag.values.insert(lag.values.end(), vals, vals + nc);
    THICKEN_PETSC_CALL(MatRestoreRow(factored_, r, &nc, &cols, &vals));
    lag.row_start.push_back(static_cast<std::int64_t>(lag.columns.size()));
  }
  if (upper_only_) THICKEN_PETSC_CALL(MatRestoreRowUpperTriangular(factored_));
  return lag;
}

void PetscResistanceSolver::apply_lag(const SolverLag& lag) {
  if (lag.row_start.empty()) return policy_->restore(lag.counts, false);
  PetscInt first, last;
  THICKEN_PETSC_CALL(MatGetOwnershipRange(A_, &first, &last));
  // The saved rows may be those of every rank: take this rank's.
  const std::int64_t rows = static_cast<std::int64_t>(lag.row_start.size()) - 1;
  if (first < lag.first_row || last > lag.first_row + rows)
    throw SolveError("the saved preconditioner matrix does not fit the restored system");
  std::vector<PetscInt> cols;
  for (PetscInt r = first; r < last; ++r) {
    const std::int64_t b = lag.row_start[r - lag.first_row], e = lag.row_start[r - lag.first_row + 1];
    cols.assign(lag.columns.begin() + b, lag.columns.begin() + e);
    THICKEN_PETSC_CALL(
        MatSetValues(A_, 1, &r, static_cast<PetscInt>(cols.size()), cols.data(), lag.values.data() + b, INSERT_VALUES));
  }
  THICKEN_PETSC_CALL(MatAssemblyBegin(A_, MAT_FINAL_ASSEMBLY));
  THICKEN_PETSC_CALL(MatAssemblyEnd(A_, MAT_FINAL_ASSEMBLY));
  // Factorise it now; the next assembly reuses this factor as the original run did.
  set_operators(false);
  THICKEN_PETSC_CALL(KSPSetUp(ksp_));
  keep_factored_matrix();
  policy_->restore(lag.counts, true);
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
  THICKEN_PETSC_CALL(MatSetValuesBlocked(A_, 1, &rows_[i], 1, &rows_[i], d, ADD_VALUES));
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
    THICKEN_PETSC_CALL(MatSetValuesBlocked(A_, 1, &rows_[r], 1, &rows_[c], v, ADD_VALUES));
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
  if (values_) THICKEN_PETSC_CALL(MatSeqSBAIJRestoreArray(stored_, &values_));
  values_ = nullptr;
  THICKEN_PETSC_CALL(MatAssemblyBegin(A_, MAT_FINAL_ASSEMBLY));
  THICKEN_PETSC_CALL(MatAssemblyEnd(A_, MAT_FINAL_ASSEMBLY));
  // Lagged preconditioner: reuse the factor (fixed -thicken_pc_lag, or adaptive); CG corrects
  // the difference.
  const bool lagged = policy_->end_assembly();
  set_operators(lagged);
  if (!lagged) keep_factored_matrix();  // the next solve factorises these values
}

// The pair's solves do not go through KSPSolve, which would show the KSP for -ksp_view.
void PetscResistanceSolver::view_after_solve() {
  if (view_) THICKEN_PETSC_CALL(KSPViewFromOptions(ksp_, nullptr, "-ksp_view"));
}

void PetscResistanceSolver::set_operators(bool lagged) {
  THICKEN_PETSC_CALL(KSPSetReusePreconditioner(ksp_, lagged ? PETSC_TRUE : PETSC_FALSE));
  THICKEN_PETSC_CALL(KSPSetOperators(ksp_, A_, A_));
}

PetscReal PetscResistanceSolver::residual_norm(Vec x, Vec b) {
  PetscReal norm;
  THICKEN_PETSC_CALL(MatMult(A_, x, r_));
  THICKEN_PETSC_CALL(VecAYPX(r_, -1.0, b));
  THICKEN_PETSC_CALL(VecNorm(r_, NORM_2, &norm));
  return norm;
}

KSPConvergedReason PetscResistanceSolver::krylov_solve(const std::vector<double>& x, PetscInt& its,
                                                      PetscReal& residual) {
  PetscReal bnorm = 0, rnorm = 0;
  THICKEN_PETSC_CALL(VecNorm(b_, NORM_2, &bnorm));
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
    THICKEN_PETSC_CALL(KSPSetTolerances(ksp_, tolerance_ * bnorm / rnorm, PETSC_DEFAULT, PETSC_DEFAULT, PETSC_DEFAULT));
    THICKEN_PETSC_CALL(KSPSolve(ksp_, r_, d_));
    THICKEN_PETSC_CALL(VecAXPY(x_, 1.0, d_));
  } else {
    if (!warm) THICKEN_PETSC_CALL(VecSet(x_, 0.0));
    THICKEN_PETSC_CALL(KSPSetTolerances(ksp_, tolerance_, PETSC_DEFAULT, PETSC_DEFAULT, PETSC_DEFAULT));
    THICKEN_PETSC_CALL(KSPSolve(ksp_, b_, x_));
  }
  THICKEN_PETSC_CALL(KSPGetConvergedReason(ksp_, &reason));
  THICKEN_PETSC_CALL(KSPGetIterationNumber(ksp_, &its));
  THICKEN_PETSC_CALL(KSPGetResidualNorm(ksp_, &residual));
  return reason;
}

SolveStats PetscResistanceSolver::solve(const std::vector<double>& rhs, std::vector<double>& x,
                                        const char* what) {
  to_vec(rhs, b_);
  PetscInt its;
  SolveStats st;
  KSPConvergedReason reason = krylov_solve(x, its, st.residual);
  if (reason < 0 && policy_->lagged()) {
    // The lagged factor was not good enough: refactorise now and solve again.
    policy_->refactorised();
    set_operators(false);
    keep_factored_matrix();
    reason = krylov_solve(x, its, st.residual);
  }
  st.iterations = static_cast<int>(its);
  policy_->count_solve(its);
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
  if (policy_->lagged()) {
    // The lockstep CG, not KSPMatSolve: PETSc 3.18's KSPMatSolve has a block method for
    // KSPHPDDM and KSPPREONLY only, and for KSPCG solves the columns one after the other, so
    // each PC application would be a one-column pass over the factor and each product a
    // one-column MatMult. Solved that way (as solve() one by one does) the Solve stage took 27%
    // more time at N = 10⁴ (docs/performance.md, "Measurements behind the code").
    if (correction_) {
      std::pair<SolveStats, SolveStats> st;
      if (lockstep_cg(rhs1, x1, rhs2, x2, st)) {
        view_after_solve();
        return st;
      }
    }
    return ResistanceSolver::solve_two(rhs1, x1, what1, rhs2, x2, what2);  // refactorises if need be
  }
  // A fresh factor solves exactly (CG would stop after its first iteration): both systems in
  // one application of it (PCMatApply: the thicken PC's one pass for both columns), no warm
  // start needed. KSPSetUp factorises.
  const std::vector<double>* rhs[2] = {&rhs1, &rhs2};
  std::vector<double>* x[2] = {&x1, &x2};
  const char* what[2] = {what1, what2};
  Vec column;
  for (PetscInt k = 0; k < 2; ++k) {
    THICKEN_PETSC_CALL(MatDenseGetColumnVecWrite(rhs_two_, k, &column));
    to_vec(*rhs[k], column);
    THICKEN_PETSC_CALL(MatDenseRestoreColumnVecWrite(rhs_two_, k, &column));
  }
  THICKEN_PETSC_CALL(KSPSetUp(ksp_));
  PC pc;
  THICKEN_PETSC_CALL(KSPGetPC(ksp_, &pc));
  PCFailedReason failed;
  THICKEN_PETSC_CALL(PCGetFailedReason(pc, &failed));
  if (failed != PC_NOERROR)
    throw SolveError(std::string("the factorisation for the ") + what1 + " and " + what2 +
                     " solves failed: " + PCFailedReasons[failed] +
                     (factor_failure().empty() ? "" : ": " + factor_failure()));
  THICKEN_PETSC_CALL(PCMatApply(pc, rhs_two_, x_two_));
  SolveStats st[2];
  Vec rhs_column;
  for (PetscInt k = 0; k < 2; ++k) {
    // The true residual, as the Krylov solves report it.
    PetscReal bnorm;
    THICKEN_PETSC_CALL(MatDenseGetColumnVecRead(x_two_, k, &column));
    THICKEN_PETSC_CALL(MatDenseGetColumnVecRead(rhs_two_, k, &rhs_column));
    st[k].residual = residual_norm(column, rhs_column);
    THICKEN_PETSC_CALL(VecNorm(rhs_column, NORM_2, &bnorm));
    from_vec(column, *x[k]);
    THICKEN_PETSC_CALL(MatDenseRestoreColumnVecRead(rhs_two_, k, &rhs_column));
    THICKEN_PETSC_CALL(MatDenseRestoreColumnVecRead(x_two_, k, &column));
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
    policy_->count_solve(1);
  }
  view_after_solve();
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
      THICKEN_PETSC_CALL(MatMult(s_.A_, s_.lock_[0][c], s_.lock_[1][c]));
      vec_to_column(s_.lock_[1][c], c, w);
    }
  }
  void precondition(const double* r, double* z, const bool use[2]) override {
    const std::size_t unknowns = 3 * static_cast<std::size_t>(s_.n_);
    if (s_.own_ && s_.own_->solve_interleaved(r, z, use, unknowns)) return;
    PC pc;
    THICKEN_PETSC_CALL(KSPGetPC(s_.ksp_, &pc));
    if (use[0] && use[1]) {
      Vec column;
      for (PetscInt c = 0; c < 2; ++c) {
        THICKEN_PETSC_CALL(MatDenseGetColumnVecWrite(s_.rhs_two_, c, &column));
        column_to_vec(r, static_cast<int>(c), column);
        THICKEN_PETSC_CALL(MatDenseRestoreColumnVecWrite(s_.rhs_two_, c, &column));
      }
      THICKEN_PETSC_CALL(PCMatApply(pc, s_.rhs_two_, s_.x_two_));
      for (PetscInt c = 0; c < 2; ++c) {
        THICKEN_PETSC_CALL(MatDenseGetColumnVecRead(s_.x_two_, c, &column));
        vec_to_column(column, static_cast<int>(c), z);
        THICKEN_PETSC_CALL(MatDenseRestoreColumnVecRead(s_.x_two_, c, &column));
      }
      return;
    }
    const int c = use[0] ? 0 : 1;
    column_to_vec(r, c, s_.lock_[0][c]);
    THICKEN_PETSC_CALL(PCApply(pc, s_.lock_[0][c], s_.lock_[1][c]));
    vec_to_column(s_.lock_[1][c], c, z);
  }

 private:
  PetscResistanceSolver& s_;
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
  THICKEN_PETSC_CALL(KSPGetTolerances(ksp_, nullptr, nullptr, nullptr, &max_its));
  LockstepOperator op(*this);
  const LockstepResult result = lockstep_->solve(comm_, 3 * static_cast<std::size_t>(n_), lock_rhs_.data(),
                                                 lock_x_.data(), warm, tolerance_, static_cast<int>(max_its), op);
  ++(result.converged ? lockstep_counts_.solved : lockstep_counts_.failed);
  if (!result.converged) return false;
  deinterleave(lock_x_, x);
  SolveStats out[2];
  for (int k = 0; k < 2; ++k) {
    out[k] = {result.iterations[k], result.residual[k]};
    policy_->count_solve(result.iterations[k]);
  }
  st = {out[0], out[1]};
  return true;
}

long PetscResistanceSolver::supernode_rows() const { return own_ ? own_->supernode_rows() : 0; }
long PetscResistanceSolver::supernode_root_rows() const { return own_ ? own_->supernode_root_rows() : 0; }
long PetscResistanceSolver::factor_blocks() const { return own_ ? own_->factor_blocks() : 0; }
double PetscResistanceSolver::factor_work_per_block() const { return own_ ? own_->factor_work_per_block() : 0; }
bool PetscResistanceSolver::single_precision_passes() const { return own_ && own_->single_precision_passes(); }
long PetscResistanceSolver::single_precision_blocks() const { return own_ ? own_->single_precision_blocks() : -1; }
PetscResistanceSolver::SeparatorFronts PetscResistanceSolver::separator_fronts() const {
  return own_ && own_->distributed() ? own_->separator() : SeparatorFronts{};
}
long PetscResistanceSolver::max_separator_unknowns() const {
  return own_ && own_->distributed() ? own_->max_separator() : 0;
}

void PetscResistanceSolver::choose_distributed_factor(const std::vector<PairIndex>& pattern) {
  // The separator as SubdomainCholesky takes it: particles coupled to a lower rank's. A rank
  // touches its own and the higher ranks' coupled to its particles; the tree of the same
  // blocks (global block rows) gives the fronts.
  std::vector<int> touched;
  std::vector<char> in_separator(n_, 0);
  for (const auto& [i, j] : pattern)
    for (int k : {i, j}) {
      const int other = k == i ? j : i;
      if (!mine(k) || mine(other)) continue;
      if (rows_[other] < rows_[k]) in_separator[k] = 1;
      touched.push_back(static_cast<int>(std::max(rows_[k], rows_[other])));
    }
  std::sort(touched.begin(), touched.end());
  touched.erase(std::unique(touched.begin(), touched.end()), touched.end());
  long own = std::count(in_separator.begin(), in_separator.end(), 1), rows = n_;
  MPI_Allreduce(MPI_IN_PLACE, &own, 1, MPI_LONG, MPI_SUM, comm_);
  MPI_Allreduce(MPI_IN_PLACE, &rows, 1, MPI_LONG, MPI_SUM, comm_);
  SeparatorTree tree(comm_);
  tree.analyse(touched, static_cast<int>(rows));
  own_->choose_by_separator(
      {3 * own, tree.largest_front(), tree.depth(), tree.critical_path_flops(), tree.total_flops()});
}

std::string PetscResistanceSolver::factor_failure() const { return own_ ? own_->failure() : std::string(); }

std::string PetscResistanceSolver::description() const {
  KSPType ksp_type;
  THICKEN_PETSC_CALL(KSPGetType(ksp_, &ksp_type));
  PC pc;
  THICKEN_PETSC_CALL(KSPGetPC(ksp_, &pc));
  std::string pc_name;
  if (own_) {
    pc_name = own_->name();
  } else {
    PCType pc_type;
    THICKEN_PETSC_CALL(PCGetType(pc, &pc_type));
    pc_name = pc_type;
    MatSolverType package = nullptr;
    if (factor_pc_) THICKEN_PETSC_CALL(PCFactorGetMatSolverType(pc, &package));
    // PETSc's own factorisation keeps the matrix's (nested-dissection) order; the packages reorder.
    if (package)
      pc_name += std::string(" (") + package +
                 (std::strcmp(package, MATSOLVERPETSC) == 0 && reorder_ ? ", nested-dissection order)" : ")");
  }
  const std::string lag = direct_               ? ""
                          : policy_->adaptive() ? ", adaptive lag"
                                                : ", lag " + std::to_string(policy_->lag());
  return std::string(ksp_type) + " + " + pc_name + lag;
}

void PetscResistanceSolver::set_relative_tolerance(double rtol, double looser) {
  tolerance_ = std::max(rtol, std::max(looser, 1.0) * rtol_);
}

void PetscResistanceSolver::multiply(const std::vector<double>& x, std::vector<double>& y) {
  to_vec(x, x_);
  THICKEN_PETSC_CALL(MatMult(A_, x_, b_));
  from_vec(b_, y);
}

bool PetscResistanceSolver::fuses_products() const { return block_product_ || cross_; }

void PetscResistanceSolver::multiply_interleaved(const double* x, double* y) {
  if (block_product_)
    multiply_symmetric_blocks(A_, x, y);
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
    THICKEN_PETSC_CALL(PetscLogStageSetActive(stage_ids[k], active ? PETSC_TRUE : PETSC_FALSE));
}

}  // namespace thicken
