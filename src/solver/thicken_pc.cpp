#include "thicken_pc.hpp"
#include "mumps_cholesky.hpp"
#include "petsc_check.hpp"
#include "subdomain_cholesky.hpp"
#include "thicken/petsc_solver.hpp"
#include <petsc/private/pcimpl.h>
#include <algorithm>
#include <cstdio>
#include <exception>

namespace thicken {

static_assert(ThickenPC::kSupernodeRows == BlockCholesky::kSupernodalRoot);

ThickenPC::ThickenPC(MPI_Comm comm) : comm_(comm) {}
ThickenPC::~ThickenPC() = default;

void ThickenPC::use(Kernel k, bool mumps_fallback) {
  block_.reset();
  subdomain_.reset();
  mumps_.reset();
  kernel_ = k;
  const int chain = BlockCholesky::kSupernodeChain, root = static_cast<int>(supernode_rows_);
  if (k == Kernel::block) {
    block_ = std::make_unique<BlockCholesky>();
    block_->set_supernodes(chain, root);
    block_->set_single_precision_from(single_precision_blocks_);
  } else if (k == Kernel::subdomain) {
    subdomain_ = std::make_unique<SubdomainCholesky>(comm_);
    subdomain_->set_supernodes(chain, root);
    subdomain_->set_single_precision_from(single_precision_blocks_);
  }
  if (k == Kernel::mumps || (k == Kernel::subdomain && mumps_fallback)) mumps_ = std::make_unique<MumpsCholesky>(comm_);
}

void ThickenPC::choose_by_separator(const PetscResistanceSolver::SeparatorFronts& separator) {
  separator_ = separator;
  if (!subdomain_) return;
  // Each front is factorised densely by one rank, in time growing as the cube of its size, while
  // the ranks above it in the tree wait: the limit keeps the largest a small part of a step
  // (docs/numerics.md).
  kernel_ = mumps_ && separator.largest_front > max_separator_ ? Kernel::mumps : Kernel::subdomain;
}

void ThickenPC::set_options(PetscInt supernode_rows, PetscInt single_precision_blocks, PetscInt max_separator) {
  supernode_rows_ = supernode_rows, single_precision_blocks_ = single_precision_blocks, max_separator_ = max_separator;
  const int chain = BlockCholesky::kSupernodeChain, root = static_cast<int>(supernode_rows_);
  if (block_) block_->set_supernodes(chain, root), block_->set_single_precision_from(single_precision_blocks_);
  if (subdomain_)
    subdomain_->set_supernodes(chain, root), subdomain_->set_single_precision_from(single_precision_blocks_);
}

void ThickenPC::forget_pattern() {
  if (block_) block_->forget_pattern();
  if (subdomain_) subdomain_->forget_pattern();
  if (mumps_) mumps_->forget_pattern();
}

void ThickenPC::disable_single_precision() {
  single_precision_blocks_ = -1;
  if (block_) block_->set_single_precision_from(-1);
  if (subdomain_) subdomain_->set_single_precision_from(-1);
}

void ThickenPC::check_options() const {
  auto refuse = [](const char* name, long value, const char* range, const char* what) {
    throw SolveError(std::string("option -pc_thicken_") + name + ": " + std::to_string(value) +
                     " is outside the allowed range " + range + " (" + what + ")");
  };
  if (supernode_rows_ < 0)
    refuse("supernode_rows", supernode_rows_, "[0, inf)",
           "block rows of the top separator from which the block Cholesky uses supernodes; 0: never");
  if (single_precision_blocks_ < -1)
    refuse("single_precision_blocks", single_precision_blocks_, "[-1, inf)",
           "strictly lower blocks of the factor from which the lagged solves read it in single precision; -1: never");
  if (max_separator_ < 0)
    refuse("max_separator", max_separator_, "[0, inf)", "unknowns of the separator's largest front; 0: always MUMPS");
}

const char* ThickenPC::name() const {
  switch (kernel_) {
    case Kernel::block:
      return kBlockCholeskyName;
    case Kernel::subdomain:
      return kSubdomainCholeskyName;
    case Kernel::mumps:
      return kMumpsCholeskyName;
    case Kernel::none:
      break;
  }
  return "thicken (no kernel chosen yet)";
}

template <class R, class F>
R ThickenPC::of_own_cholesky(F f, R otherwise) const {
  if (kernel_ == Kernel::block) return f(*block_);
  if (kernel_ == Kernel::subdomain) return f(*subdomain_);
  return otherwise;
}

long ThickenPC::supernode_rows() const {
  return of_own_cholesky([](const auto& c) -> long { return c.supernode_rows(); }, 0L);
}
long ThickenPC::supernodes() const {
  return of_own_cholesky([](const auto& c) -> long { return c.supernodes(); }, 0L);
}
long ThickenPC::factor_blocks() const {
  return of_own_cholesky([](const auto& c) { return c.factor_blocks(); }, 0L);
}
double ThickenPC::factor_work_per_block() const {
  return of_own_cholesky([](const auto& c) { return c.factor_work_per_block(); }, 0.0);
}
bool ThickenPC::single_precision_passes() const {
  return of_own_cholesky([](const auto& c) { return c.has_single_precision(); }, false);
}

std::string ThickenPC::failure() const {
  switch (kernel_) {
    case Kernel::block:
      return block_->failure();
    case Kernel::subdomain:
      return subdomain_->failure();
    case Kernel::mumps:
      return mumps_->failure();
    case Kernel::none:
      break;
  }
  return "";
}

bool ThickenPC::solve_interleaved(const double* r, double* z, const bool use[2], std::size_t unknowns) {
  constexpr BlockCholesky::Precision kSingle = BlockCholesky::Precision::single;  // where a copy is kept
  if (kernel_ == Kernel::block) {
    if (use[0] && use[1]) {
      std::copy(r, r + 2 * unknowns, z);
      block_->solve(z, 2, kSingle);
      return true;
    }
    const int c = use[0] ? 0 : 1;
    for (std::size_t u = 0; u < unknowns; ++u) z[2 * u + c] = r[2 * u + c];
    block_->solve_one_of_two(z, c, kSingle);
    return true;
  }
  if (kernel_ == Kernel::subdomain) {
    if (use[0] && use[1])
      subdomain_->solve_interleaved(r, z, kSingle);
    else
      subdomain_->solve_one_of_two(r, z, use[0] ? 0 : 1, kSingle);
    return true;
  }
  return false;
}

void ThickenPC::set_up(PC pc) {
  Mat A, P;
  THICKEN_PETSC_CALL(PCGetOperators(pc, &A, &P));
  bool ok = false;
  if (kernel_ == Kernel::block) {
    PetscBool sbaij = PETSC_FALSE;
    THICKEN_PETSC_CALL(PetscObjectTypeCompare((PetscObject)P, MATSEQSBAIJ, &sbaij));
    PetscInt bs;
    THICKEN_PETSC_CALL(MatGetBlockSize(P, &bs));
    if (!sbaij || bs != 3) throw SolveError("block Cholesky: the matrix must be sequential SBAIJ with 3×3 blocks");
    if (!block_->analysed()) {
      PetscInt rows;
      const PetscInt *ia, *ja;
      PetscBool done;
      THICKEN_PETSC_CALL(MatGetRowIJ(P, 0, PETSC_FALSE, PETSC_TRUE, &rows, &ia, &ja, &done));
      if (!done) throw SolveError("block Cholesky: MatGetRowIJ gave no block pattern");
      block_->analyse(static_cast<int>(rows), ia, ja);
      THICKEN_PETSC_CALL(MatRestoreRowIJ(P, 0, PETSC_FALSE, PETSC_TRUE, &rows, &ia, &ja, &done));
    }
    PetscScalar* values;
    THICKEN_PETSC_CALL(MatSeqSBAIJGetArray(P, &values));
    ok = block_->factorise(values) < 0;
    THICKEN_PETSC_CALL(MatSeqSBAIJRestoreArray(P, &values));
  } else if (kernel_ == Kernel::subdomain) {
    ok = subdomain_->factor(P).empty();
  } else if (kernel_ == Kernel::mumps) {
    ok = mumps_->factor(P).empty();
  } else {
    throw SolveError("PC thicken: no factorisation chosen (PetscResistanceSolver chooses one)");
  }
  ++factorisations_;
  THICKEN_PETSC_CALL(PCSetFailedReason(pc, ok ? PC_NOERROR : PC_FACTOR_NUMERIC_ZEROPIVOT));
}

void ThickenPC::apply(Vec b, Vec x) {
  if (kernel_ == Kernel::block) {
    THICKEN_PETSC_CALL(VecCopy(b, x));
    PetscScalar* a;
    THICKEN_PETSC_CALL(VecGetArray(x, &a));
    block_->solve(a, 1);
    THICKEN_PETSC_CALL(VecRestoreArray(x, &a));
  } else if (kernel_ == Kernel::subdomain) {
    with_arrays(b, x, [&](const PetscScalar* in, PetscScalar* out) { subdomain_->solve(&in, &out, 1); });
  } else if (kernel_ == Kernel::mumps) {
    mumps_->solve(b, x);
  } else {
    throw SolveError("PC thicken: applied before its set-up");
  }
}

// The columns of the dense B in one pass over the factor, into X.
void ThickenPC::apply_columns(Mat B, Mat X) {
  if (kernel_ == Kernel::mumps) return mumps_->solve(B, X);
  if (kernel_ == Kernel::block) {
    PetscInt rows;
    THICKEN_PETSC_CALL(MatGetSize(B, &rows, nullptr));
    if (rows != 3 * block_->blocks()) throw SolveError("block Cholesky: right-hand sides of another size");
  }
  if (kernel_ == Kernel::none) throw SolveError("PC thicken: applied before its set-up");
  with_dense_columns(B, X, name(), [&](const double* const* b, double* const* x, int columns) {
    if (kernel_ == Kernel::block)
      block_->solve(b, x, columns);
    else
      subdomain_->solve(b, x, columns);
  });
}

void ThickenPC::view(PetscViewer viewer) const {
  PetscBool ascii = PETSC_FALSE;
  THICKEN_PETSC_CALL(PetscObjectTypeCompare((PetscObject)viewer, PETSCVIEWERASCII, &ascii));
  if (!ascii) return;
  auto line = [&](const std::string& text) {
    THICKEN_PETSC_CALL(PetscViewerASCIIPrintf(viewer, "%s\n", text.c_str()));
  };
  auto sum = [&](double v) {
    MPI_Allreduce(MPI_IN_PLACE, &v, 1, MPI_DOUBLE, MPI_SUM, comm_);
    return v;
  };
  line(std::string("factorisation: ") + name());
  line(
      "ordering: METIS nested dissection of the particles' pair graph (thicken's), each particle's 3 unknowns "
      "together");
  if (distributed())
    line("across ranks: the subdomain Cholesky while the separator tree's largest front has at most " +
         std::to_string(max_separator_) + " unknowns" + (mumps_ ? ", else MUMPS" : "") +
         " (-pc_thicken_max_separator); separator at the last pattern: " + std::to_string(separator_.unknowns) +
         " unknowns, largest front " + std::to_string(separator_.largest_front) + ", tree depth " +
         std::to_string(separator_.depth));
  if (own_cholesky()) {
    // Collective sums first (every rank views), then the lines.
    const double blocks = sum(static_cast<double>(factor_blocks()));
    const double panel_rows = sum(static_cast<double>(supernode_rows()));
    const double supernode_count = sum(static_cast<double>(supernodes()));
    const double single_ranks = sum(single_precision_passes() ? 1.0 : 0.0);
    PetscInt rows = 0;
    if (kernel_ == Kernel::block)
      rows = block_->blocks();
    else
      rows = subdomain_->interior_blocks();
    const double all_rows = sum(static_cast<double>(rows));
    char text[400];
    std::snprintf(text, sizeof text,
                  "block rows %.0f (3x3 blocks%s); L: %.0f strictly lower blocks (%.0f nonzeros, %.1f MB), "
                  "work per block %.2f",
                  all_rows, kernel_ == Kernel::subdomain ? ", the ranks' interiors" : "", blocks,
                  9 * blocks + 6 * all_rows, 72e-6 * blocks, factor_work_per_block());
    line(text);
    std::snprintf(text, sizeof text,
                  "supernodes %.0f, %.0f block rows in dense panels (-pc_thicken_supernode_rows %ld)", supernode_count,
                  panel_rows, static_cast<long>(supernode_rows_));
    line(text);
    std::snprintf(text, sizeof text,
                  "precision: factorisation and fresh solves in double; lagged passes in %s "
                  "(-pc_thicken_single_precision_blocks %ld)",
                  single_ranks > 0 ? "single (a single-precision copy of L)" : "double",
                  static_cast<long>(single_precision_blocks_));
    line(text);
  } else if (kernel_ == Kernel::mumps) {
    char text[200];
    std::snprintf(text, sizeof text, "MUMPS: ordering %s, %.3g flops in the last factorisation",
                  mumps_->ordering_used() == 1 ? "thicken's (PERM_IN)" : "MUMPS's own", mumps_->factor_flops());
    line(text);
  }
  line("factorisations: " + std::to_string(factorisations_) + (lag_text_.empty() ? "" : ", " + lag_text_));
}

namespace {

ThickenPC* data(PC pc) { return static_cast<ThickenPC*>(pc->data); }

PetscErrorCode pc_set_up(PC pc) {
  return guarded("PCSetUp_Thicken", [&] { data(pc)->set_up(pc); });
}

PetscErrorCode pc_apply(PC pc, Vec b, Vec x) {
  return guarded("PCApply_Thicken", [&] { data(pc)->apply(b, x); });
}

PetscErrorCode pc_mat_apply(PC pc, Mat B, Mat X) {
  return guarded("PCMatApply_Thicken", [&] { data(pc)->apply_columns(B, X); });
}

PetscErrorCode pc_view(PC pc, PetscViewer viewer) {
  return guarded("PCView_Thicken", [&] { data(pc)->view(viewer); });
}

PetscErrorCode pc_reset(PC pc) {
  return guarded("PCReset_Thicken", [&] { data(pc)->forget_pattern(); });
}

PetscErrorCode pc_destroy(PC pc) {
  delete data(pc);
  pc->data = nullptr;
  return 0;
}

PetscErrorCode pc_set_from_options(PC pc, PetscOptionItems* PetscOptionsObject) {
  ThickenPC* t = data(pc);
  PetscInt rows = t->supernode_root_rows(), single = t->single_precision_blocks(), separator = t->max_separator();
  PetscFunctionBegin;
  PetscOptionsHeadBegin(PetscOptionsObject, "thicken's sparse Cholesky preconditioner");
  PetscCall(PetscOptionsInt("-pc_thicken_supernode_rows",
                            "Block Cholesky: supernodes from a top separator of this many block rows (0: never)",
                            "ThickenPC", rows, &rows, nullptr));
  PetscCall(
      PetscOptionsInt("-pc_thicken_single_precision_blocks",
                      "Lagged CG passes read factors of at least this many blocks in single precision (-1: never)",
                      "ThickenPC", single, &single, nullptr));
  PetscCall(PetscOptionsInt("-pc_thicken_max_separator",
                            "Across ranks: the subdomain Cholesky while the separator tree's largest front has at most "
                            "this many unknowns, else MUMPS (0: always MUMPS)",
                            "ThickenPC", separator, &separator, nullptr));
  PetscOptionsHeadEnd();
  t->set_options(rows, single, separator);
  PetscFunctionReturn(0);
}

PetscErrorCode pc_create(PC pc) {
  return guarded("PCCreate_Thicken", [&] {
    pc->data = new ThickenPC(PetscObjectComm((PetscObject)pc));
    pc->ops->setup = pc_set_up;
    pc->ops->apply = pc_apply;
    pc->ops->matapply = pc_mat_apply;
    pc->ops->applysymmetricleft = nullptr;
    pc->ops->view = pc_view;
    pc->ops->reset = pc_reset;
    pc->ops->destroy = pc_destroy;
    pc->ops->setfromoptions = pc_set_from_options;
  });
}

}  // namespace

void register_thicken_pc() { THICKEN_PETSC_CALL(PCRegister(kThickenPC, pc_create)); }

ThickenPC* thicken_pc(PC pc) {
  PetscBool same = PETSC_FALSE;
  THICKEN_PETSC_CALL(PetscObjectTypeCompare((PetscObject)pc, kThickenPC, &same));
  return same ? data(pc) : nullptr;
}

}  // namespace thicken
