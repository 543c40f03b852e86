// thicken's own sparse Cholesky factorisations as a registered PETSc preconditioner, type
// "thicken" (-pc_type thicken; the resistance solver's default). Its kernel is one of
//   block      thicken's block Cholesky (one rank, sequential SBAIJ, block_cholesky.hpp),
//   subdomain  the subdomain Cholesky across ranks (MPISBAIJ, subdomain_cholesky.hpp),
//   mumps      MUMPS called directly in thicken's order (mumps_cholesky.hpp),
// and across ranks with SBAIJ the subdomain Cholesky while the separator tree's largest front
// has at most -pc_thicken_max_separator unknowns, else MUMPS (choose_by_separator). Its options, read by
// PCSetFromOptions under the PC's prefix (so -help lists them):
//   -pc_thicken_supernode_rows <300>            the block Cholesky's supernodes (0: never)
//   -pc_thicken_single_precision_blocks <70000> lagged passes over factors of at least this
//                                              many blocks read a single-precision copy (-1: never)
//   -pc_thicken_max_separator <3000>           unknowns of the largest separator front up to
//                                              which the subdomain Cholesky factorises (0: always MUMPS)
// PCSetUp factorises the preconditioning matrix (a failure sets PC_FACTOR_NUMERIC_ZEROPIVOT,
// so KSP stops with DIVERGED_PC_FAILED, the diagnosis in failure()); PCApply and PCMatApply
// solve with the factor, the columns of PCMatApply in one pass; -ksp_view describes the
// factorisation.
#pragma once
#include "block_cholesky.hpp"
#include "thicken/petsc_solver.hpp"
#include <petscksp.h>
#include <memory>
#include <string>

namespace thicken {

class MumpsCholesky;
class SubdomainCholesky;

inline constexpr const char* kThickenPC = "thicken";  // the PCType
// What descriptions (-ksp_view, `thicken bench`, run logs) call the kernels.
inline constexpr const char* kBlockCholeskyName = "thicken block Cholesky (nested-dissection order)";
inline constexpr const char* kSubdomainCholeskyName = "thicken block Cholesky of each rank's interior, separator tree";
inline constexpr const char* kMumpsCholeskyName = "MUMPS Cholesky in thicken's nested-dissection order";

// Registers the type (PCRegister; every PetscResistanceSolver does it).
void register_thicken_pc();

class ThickenPC {
 public:
  enum class Kernel { none, block, subdomain, mumps };
  // The options' defaults (PetscResistanceSolver's, which the parameter table lists).
  static constexpr long kSupernodeRows = PetscResistanceSolver::kSupernodeRows;
  static constexpr long kSinglePrecisionBlocks = PetscResistanceSolver::kSinglePrecisionBlocks;
  static constexpr long kMaxSeparator = PetscResistanceSolver::kMaxSeparator;

  explicit ThickenPC(MPI_Comm comm);
  ~ThickenPC();
  ThickenPC(const ThickenPC&) = delete;
  ThickenPC& operator=(const ThickenPC&) = delete;

  // Chooses the kernel (and makes it, so that its errors, e.g. a refused -mat_mumps_* option,
  // are thrown here, not inside a PETSc call). `mumps_fallback` with the subdomain kernel:
  // MUMPS above the separator limit (choose_by_separator).
  void use(Kernel k, bool mumps_fallback = false);
  Kernel kernel() const { return kernel_; }
  // Across ranks, at each new pattern: the subdomain Cholesky, or MUMPS when the separator
  // tree's largest front has more than -pc_thicken_max_separator unknowns.
  void choose_by_separator(const PetscResistanceSolver::SeparatorFronts& separator);
  const PetscResistanceSolver::SeparatorFronts& separator() const { return separator_; }
  bool distributed() const { return subdomain_ != nullptr; }  // the subdomain kernel (or MUMPS for a large separator)
  void forget_pattern();
  // Without a Krylov method to correct them (-ksp_type preonly): no single-precision passes.
  void disable_single_precision();
  // The text of the solver's lag in -ksp_view ("adaptive lag", "lag 3").
  void set_lag_text(std::string text) { lag_text_ = std::move(text); }

  // The options, as PCSetFromOptions read them, and checked: throws SolveError naming one out
  // of range.
  void set_options(PetscInt supernode_rows, PetscInt single_precision_blocks, PetscInt max_separator);
  void check_options() const;
  long supernode_root_rows() const { return supernode_rows_; }
  long single_precision_blocks() const { return single_precision_blocks_; }
  long max_separator() const { return max_separator_; }

  const char* name() const;  // the kernel's description
  bool uses_mumps() const { return kernel_ == Kernel::mumps; }
  // The block or subdomain Cholesky factorises (not MUMPS): the statistics below are its.
  bool own_cholesky() const { return kernel_ == Kernel::block || kernel_ == Kernel::subdomain; }
  long supernode_rows() const;  // this rank's block rows of L in dense panels
  long supernodes() const;
  long factor_blocks() const;  // this rank's strictly lower blocks of L
  double factor_work_per_block() const;
  bool single_precision_passes() const;
  long factorisations() const { return factorisations_; }
  std::string failure() const;  // why the last factorisation failed ("" if it did not)

  // z = P⁻¹ r for the columns `use` of two interleaved ones (unknown u of column c at
  // [2u + c]), the lagged passes in single precision where a copy is kept; false (nothing done)
  // with MUMPS, whose columns go through PCMatApply.
  bool solve_interleaved(const double* r, double* z, const bool use[2], std::size_t unknowns);

  // The PC operations.
  void set_up(PC pc);
  void apply(Vec b, Vec x);
  void apply_columns(Mat B, Mat X);
  void view(PetscViewer viewer) const;
  void set_from_options(PetscOptionItems* items);

 private:
  MPI_Comm comm_;
  Kernel kernel_ = Kernel::none;
  std::unique_ptr<BlockCholesky> block_;
  std::unique_ptr<SubdomainCholesky> subdomain_;
  std::unique_ptr<MumpsCholesky> mumps_;
  PetscInt supernode_rows_ = kSupernodeRows, single_precision_blocks_ = kSinglePrecisionBlocks,
           max_separator_ = kMaxSeparator;
  PetscResistanceSolver::SeparatorFronts separator_;
  long factorisations_ = 0;
  std::string lag_text_;
  template <class R, class F>
  R of_own_cholesky(F f, R otherwise) const;
};

// The ThickenPC of pc, or nullptr when pc is of another type.
ThickenPC* thicken_pc(PC pc);

}  // namespace thicken
