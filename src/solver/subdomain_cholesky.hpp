// Sparse Cholesky factorisation of R_FU across ranks by subdomains (a Schur-complement, or
// one-level substructuring, method; e.g. Y. Saad, Iterative Methods for Sparse Linear Systems,
// 2nd ed., SIAM 2003, §14.2). The separator S is every particle coupled to a particle of a
// lower rank; the rest of a rank's particles, its interior I_p, couple only to its own and to
// separator particles. Then
//   R = [A_II A_IS; A_SI A_SS],  A_II = diag(A_{I_p I_p}),
//   Ŝ = A_SS − Σ_p A_{S I_p} A_{I_p I_p}⁻¹ A_{I_p S},
// and each rank eliminates its interior with the block Cholesky (nested-dissection order of
// its interior) in parallel, leaving its part of Ŝ dense over the separator particles it
// touches; the separator tree (separator_tree.hpp) sums the parts and eliminates Ŝ by a nested
// dissection over the ranks, in dense fronts. A solve is the ranks' forward sweeps, the
// tree's solve (up and down, one message per tree edge each way), and the ranks' backward
// sweeps.
//
// The fronts grow as √N (on slabs a front holds three slab boundaries); beyond
// -pc_thicken_max_separator unknowns in the largest front the resistance solver uses MUMPS
// instead (docs/numerics.md).
#pragma once
#include "block_cholesky.hpp"
#include "separator_tree.hpp"
#include <petscksp.h>
#include <string>
#include <vector>

namespace thicken {

class SubdomainCholesky {
 public:
  explicit SubdomainCholesky(MPI_Comm comm);

  // The next factor() analyses afresh (the matrix was recreated with another pattern).
  void forget_pattern() { analysed_ = false; }
  // Numeric factorisation of the MPISBAIJ (block size 3) A, analysing first when its pattern is
  // new. Collective. Returns "" on success, otherwise why it failed (the same on every rank).
  std::string factor(Mat A);
  // x[c] = A⁻¹ b[c] for c < columns (at most 4): this rank's unknowns, in A's local order.
  // Collective.
  void solve(const double* const* b, double* const* x, int columns);
  // The same for two columns interleaved (unknown u of column c at [2u + c]), the passes in
  // precision p (BlockCholesky::Precision; the interior's and the separator tree's copies).
  void solve_interleaved(const double* b, double* x, BlockCholesky::Precision p = BlockCholesky::Precision::full);
  // Column `column` (0 or 1) of two interleaved ones alone, the other column of x left as it
  // is: the lockstep CG's passes once one of its systems has converged.
  void solve_one_of_two(const double* b, double* x, int column,
                        BlockCholesky::Precision p = BlockCholesky::Precision::full);
  const std::string& failure() const { return failure_; }
  int separator_unknowns() const { return 3 * separator_; }  // of the whole separator, after factor()
  const SeparatorTree& separator_tree() const { return tree_; }  // its fronts, after factor()
  int interior_blocks() const { return interior_; }          // this rank's interior particles
  // The interior's supernodes (BlockCholesky::set_supernodes), for the next analysis.
  void set_supernodes(int chain, int root) { local_.set_supernodes(chain, root); }
  // The single-precision copies of the interior and of the separator's fronts
  // (BlockCholesky::set_single_precision_from, SeparatorTree::set_single_precision_from).
  void set_single_precision_from(long blocks) {
    local_.set_single_precision_from(blocks), tree_.set_single_precision_from(blocks);
  }
  bool has_single_precision() const { return local_.has_single_precision(); }
  long factor_blocks() const { return local_.factor_blocks(); }  // this rank's strictly lower blocks of L
  // The largest of the ranks' interior factorisations' BlockCholesky::factor_work_per_block
  // (their Schur complements included; the same on every rank), after factor().
  double factor_work_per_block() const { return factor_work_per_block_; }
  int supernodes() const { return local_.supernodes(); }  // this rank's, after factor()
  int supernode_rows() const { return local_.supernode_rows(); }

 private:
  MPI_Comm comm_;
  int rank_ = 0, size_ = 1;
  bool analysed_ = false;
  BlockCholesky local_;  // this rank's interior, then its separator particles
  int owned_ = 0, interior_ = 0, separator_ = 0;  // owned blocks; this rank's interior; |S|
  double factor_work_per_block_ = 0;
  std::vector<int> position_;          // of each owned block in local_'s order
  std::vector<int> boundary_;          // S index of each of local_'s separator blocks
  std::vector<int> diagonal_source_;   // local_ slot of each stored block of A's diagonal part,
                                       // −1 − slot where it is the transpose
  std::vector<int> coupled_rows_;      // owned block rows with blocks in higher ranks' columns
  std::vector<int> coupled_start_, coupled_slots_;  // their local_ slots in column order, −1 − slot
                                                    // where the transpose is stored
  std::vector<double> values_;         // local_'s matrix
  SeparatorTree tree_;                 // Ŝ's elimination across the ranks
  std::vector<double> work_;           // a solve's interleaved columns
  std::string failure_;
  void analyse(Mat A);
  void solve_work(int M, BlockCholesky::Precision p);  // the solve of work_'s M interleaved columns, in local_'s order
  std::string factorise(Mat A);
  std::string agree(const std::string& local);  // the first failing rank's text, on every rank
};

}  // namespace thicken
