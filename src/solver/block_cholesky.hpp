// Sparse Cholesky factorisation A = L Lᵀ of a symmetric positive definite matrix of 3×3 blocks
// (R_FU on one rank: a particle's two velocities and its angular velocity), in the matrix's
// own order, which thicken makes a nested dissection of the pair graph. The numeric
// factorisation is up-looking, one block row of L at a time (T. A. Davis, Direct Methods for
// Sparse Linear Systems, SIAM 2006, §4.7, on blocks), except at the top of a large
// dissection, whose separators are factorised as dense supernodes by LAPACK and BLAS; the
// symbolic one (elimination tree, the pattern of every row of L) runs once per nonzero
// pattern. Its triangular solves take several right-hand sides in one pass, each block of L
// loaded once for all of them (the passes wait on memory, so a second column costs little
// more than the first), which the lockstep CG of the resistance solver uses.
#pragma once
#include "dense_cholesky.hpp"
#include "huge_pages.hpp"
#include <petscksp.h>
#include <string>
#include <vector>

namespace thicken {

class BlockCholesky {
 public:
  BlockCholesky();  // registers its -log_view events (on every rank that makes one, in order)
  // The pattern of the upper triangle in block CSR: block row r holds the block columns
  // ja[ia[r]], …, ja[ia[r+1] − 1], all ≥ r, ascending (the diagonal block is required).
  // With interior = m < n the block rows m, …, n − 1 are a separator: factorise eliminates
  // rows 0, …, m − 1 only and leaves the Schur complement A_SS − A_SI A_II⁻¹ A_IS of the
  // separator in separator_schur(), and a solve is forward(), the separator's own solve, then
  // backward() (SubdomainCholesky, across ranks).
  void analyse(int n, const PetscInt* ia, const PetscInt* ja, int interior = -1);
  // Supernodes (for the next analyse): when the interior's longest chain of the elimination
  // tree (parent(j) = j + 1, the nested dissection's top separator) or the separator has at
  // least `root` block rows (0: never), the chains of at least `chain` block rows and every
  // interior row above them are factorised as dense panels (dense_cholesky.hpp, syrk, gemm);
  // the result is written into L's blocks, so this is invisible to the caller.
  void set_supernodes(int chain, int root) { supernode_chain_ = chain, supernodal_root_ = root; }
  // Below a top separator of about 300 rows the block elimination is faster than dense panels;
  // chains shorter or much longer than 32 rows made the factorisation slower
  // (docs/performance.md, "Measurements behind the code").
  static constexpr int kSupernodeChain = 32, kSupernodalRoot = 300;
  bool analysed() const { return n_ >= 0; }
  void forget_pattern() { n_ = -1; }
  // Numeric factorisation from the stored blocks' values, 9 per block in the order of ja, each
  // block column by column (PETSc's BAIJ/SBAIJ storage). Returns −1 on success, otherwise the
  // block row whose pivot block is not positive definite (the factor is then unusable).
  int factorise(const double* values);
  const std::string& failure() const { return failure_; }  // why the last factorisation failed ("" if it did not)
  // The passes' precision. With set_single_precision_from(blocks), a factor of at least that
  // many strictly lower blocks (−1: none) is also stored in single precision, and a pass asked
  // for Precision::single reads that copy: half the bytes of the double one, which the passes
  // stream from memory once L outgrows the caches. It is for a preconditioner (a Krylov
  // method corrects it): its entries are L's to a relative 6·10⁻⁸, while a lagged factor's
  // error is far larger. A pass without the copy reads the double factor.
  enum class Precision { full, single };
  void set_single_precision_from(long blocks) { single_from_ = blocks; }
  bool has_single_precision() const { return single_; }  // after analyse
  // x ← A⁻¹ x for `columns` (1, 2 or 4) right-hand sides stored unknown by unknown: unknown u
  // of column c at x[columns·u + c] (one column: the natural layout).
  void solve(double* x, int columns, Precision p = Precision::full) const;
  // x ← A⁻¹ x for column `column` (0 or 1) of two interleaved ones (unknown u at x[2u + column]),
  // the other left as it is: a one-column pass.
  void solve_one_of_two(double* x, int column, Precision p = Precision::full) const;
  // With a separator, the two halves of a solve, same layout. forward: the interior's
  // x_I ← L_II⁻¹ x_I, and x_S ← x_S − L_SI x_I. backward (x_S the separator's solution):
  // x_I ← L_IIᵀ⁻¹ (x_I − L_SIᵀ x_S).
  void forward(double* x, int columns, Precision p = Precision::full) const { sweep(x, columns, true, false, p); }
  void backward(double* x, int columns, Precision p = Precision::full) const { sweep(x, columns, false, true, p); }
  // The separator's Schur complement after factorise: dense, column-major, 3(n − m) unknowns
  // square, the upper triangle (rows ≤ columns) set.
  const std::vector<double>& separator_schur() const { return schur_; }
  int interior() const { return m_; }
  int supernodes() const { return static_cast<int>(supernodes_.size()); }
  int supernode_rows() const { return static_cast<int>(panel_rows_.size()); }  // block rows in dense panels
  // x[c] = A⁻¹ b[c] for c < columns (at most 4), each a plain vector, in one pass over L.
  void solve(const double* const* b, double* const* x, int columns) const;

  int blocks() const { return n_; }
  long factor_blocks() const { return static_cast<long>(row_.size()); }  // strictly lower blocks of L
  // Σ_j c_j² / Σ_j c_j over the eliminated block columns j, c_j the blocks of L's column j with
  // its diagonal: a factorisation's block multiply-adds per block that a pass reads, the
  // factorisation's price in passes up to a factor (LagPolicy::default_factor_cost). After
  // analyse.
  double factor_work_per_block() const { return factor_work_per_block_; }

 private:
  int n_ = -1;
  int m_ = -1;  // interior block rows: n_ unless there is a separator
  int supernode_chain_ = kSupernodeChain, supernodal_root_ = kSupernodalRoot;
  // A supernode: the block rows [first, end), a chain of the elimination tree, whose columns
  // of L have the rows below (its ancestors, ascending, a separator's last) besides their own;
  // its panel holds those columns densely at panels_[panel], rows() × columns() unknowns,
  // stored by rows (factorise_supernodes).
  struct Supernode {
    int first = 0, end = 0;
    std::vector<int> below;
    std::size_t panel = 0;
    int columns() const { return 3 * (end - first); }
    int rows() const { return 3 * (end - first + static_cast<int>(below.size())); }
    int position(int r) const;  // the panel's block row of row r (r in the supernode or below it)
    // The same for ascending rows r, walking `below` from p (start at p = 0).
    int position(int r, int& p) const {
      if (r < end) return r - first;
      while (below[p] < r) ++p;
      return end - first + p;
    }
  };
  std::vector<Supernode> supernodes_;
  std::vector<int> supernode_of_;  // block row → its supernode, −1 for a row eliminated by blocks
  std::vector<int> panel_rows_;    // the supernodes' rows, ascending
  std::vector<int> coupled_rows_;  // those and a separator's: the rows reduced by the other columns first
  std::vector<int> separator_rows_;  // m_ … n_ − 1
  HugePageVector<double> panels_;
  DenseCholesky dense_;            // a supernode's diagonal block and the rows below it
  std::vector<double> update_;
  std::vector<int> relative_;      // scratch: where an update's rows go (a panel's rows, Ŝ's unknowns)
  // Upper triangle of A by columns: for block column k the rows r < k at upper_rows_ and the
  // value slots at upper_slots_ (from upper_start_[k]); diagonal_slot_[k] is the slot of A_kk.
  std::vector<int> upper_start_, upper_rows_, upper_slots_, diagonal_slot_;
  // L's strictly lower blocks by columns: column i holds rows row_[q] for q in
  // [column_start_[i], column_start_[i+1]), ascending, block L_{row_[q], i} at 9q (row-major).
  std::vector<int> column_start_;
  HugePageVector<int> row_;
  HugePageVector<double> lower_;
  double factor_work_per_block_ = 0;
  long single_from_ = -1;
  bool single_ = false;              // lower_single_ holds L's blocks too (set_single_precision_from)
  HugePageVector<float> lower_single_;
  // Row k of L, entries t from row_start_[k], columns ascending: column column_of_[t], block
  // at position row_position_[t] of the column storage.
  std::vector<int> row_start_, row_position_, column_of_;
  std::vector<double> diagonal_inverse_;  // L_kk⁻¹ (lower triangular), row-major, 9 per block row
  std::vector<double> work_;              // the numeric factorisation's scattered row (12 per block)
  std::vector<double> schur_;             // the separator's Schur complement (see separator_schur)
  std::vector<double> lanes_;             // independent rows' scattered rows, interleaved (12 per block per lane)
  std::vector<int> lane_columns_;         // the columns those rows need (scratch of eliminate_independent_rows)
  mutable std::vector<double> columns_;   // right-hand sides interleaved unknown by unknown
  std::string failure_;
  int factorise_rows(const double* values);
  void find_supernodes(const std::vector<int>& parent, int m);
  int factorise_supernodes(const double* values);
  // Block rows (ascending) that need only the columns i with solved(i), Lanes at a time: their
  // entries of L in those columns, and for each row its scattered Schur complement, handed to
  // done(lane, row, X), before clear(rows, lanes, last row, columns used, X) zeroes X again.
  template <int Lanes, class Solved, class Done, class Clear>
  void eliminate_independent_rows(const double* values, const std::vector<int>& rows, Solved solved, Done done,
                                  Clear clear);
  // Without supernodes, the separator's rows: their interior columns, and their Schur
  // complement into schur_.
  void factorise_separator_rows(const double* values);
  template <int Lanes>
  void store_schur_column(int lane, int k, const double* X);
  // Throws unless factorised; `whole`: and without a separator (solved by forward and backward).
  void require_factor(bool whole) const;
  void sweep(double* x, int columns, bool forward, bool backward, Precision p) const;
  template <int S, class T>
  void solve_column(const T* __restrict L, double* __restrict x, bool forward, bool backward) const;
  template <int M, class T>
  void solve_columns(const T* __restrict L, double* __restrict x, bool forward, bool backward) const;
  bool reads_single(Precision p) const { return p == Precision::single && single_; }  // a pass's copy
  // Block q of L (row-major) into the single-precision copy, if kept.
  void keep_single(std::size_t q, const double* l) {
    if (single_) std::copy(l, l + 9, lower_single_.data() + 9 * q);
  }
};

// y = A x for `columns` (1 or 2) interleaved columns (unknown u of column c at [2u + c]) in
// one pass over the stored blocks of the symmetric A (the upper triangle in block CSR as for
// analyse, values as for factorise).
void multiply_symmetric_blocks(int n, const PetscInt* ia, const PetscInt* ja, const double* values, const double* x,
                               double* y, int columns = 2);
// The same for a sequential SBAIJ matrix with 3×3 blocks (or the diagonal part of an MPISBAIJ
// one).
void multiply_symmetric_blocks(Mat A, const double* x, double* y, int columns = 2);
// MatMult of such a matrix, as MATOP_MULT: no slower than PETSc's SBAIJ product at any size
// measured, and faster at most (docs/performance.md, "Measurements behind the code").
PetscErrorCode multiply_symmetric_blocks(Mat A, Vec x, Vec y);

}  // namespace thicken
