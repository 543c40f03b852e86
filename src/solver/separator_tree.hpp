// The separator's Schur complement Ŝ (subdomain_cholesky.hpp) eliminated across the ranks by a
// nested dissection over them: a multifrontal elimination whose leaves are the ranks (J. W. H.
// Liu, "The multifrontal method for sparse matrix solution", SIAM Review 34 (1992) 82–109).
//
// The ranks form a binary tree by halving: node [lo, hi) has the children [lo, mid) and
// [mid, hi), mid = lo + ⌊(hi − lo)/2⌋, and the leaves are single ranks. A separator block is
// touched by the ranks whose parts of Ŝ hold it; it belongs to the smallest node whose ranks
// include all of them. A leaf's update is its rank's part of Ŝ. A node's front is the sum of
// its two children's updates over the union of their blocks; its leader, rank lo, factorises
// the node's own blocks out of the front (dense, UᵀU) and hands the Schur complement of the
// rest, the node's update, to the parent's leader. The root's front keeps nothing. So every
// message goes between two ranks, and two fronts of one level are factorised at the same time.
// A solve passes the right-hand side up the same tree (forward substitution in each front) and
// the solution down (back substitution).
//
// With slabs a node's own blocks are the boundary between its halves, and its front also holds
// the two boundaries around it; with any decomposition whose halves are compact regions the
// fronts shrink down the tree (docs/numerics.md, "Across ranks").
#pragma once
#include "dense_cholesky.hpp"
#include <mpi.h>
#include <string>
#include <vector>

namespace thicken {

class SeparatorTree {
 public:
  explicit SeparatorTree(MPI_Comm comm);  // duplicates comm for its messages
  ~SeparatorTree();
  SeparatorTree(const SeparatorTree&) = delete;
  SeparatorTree& operator=(const SeparatorTree&) = delete;

  // This rank's separator blocks, in the order of its part of Ŝ, as indices in [0, count) that
  // all ranks number alike; every block must be touched by at least two ranks. Collective.
  void analyse(const std::vector<int>& blocks, int count);
  // Factorises Ŝ given this rank's part: 3b × 3b over its b blocks in their order, column-major,
  // the upper triangle. Collective. Returns "" or, on the leader of a front that is not positive
  // definite, why (a flag travels up with its update: the fronts above it are not factorised,
  // and the other ranks return "").
  std::string factorise(const double* part);
  // x ← Ŝ⁻¹ x over this rank's blocks, M (1, 2 or 4) columns interleaved (3M doubles per
  // block, in the blocks' order; unknown u of column c at x[M u + c]). `single`: the fronts
  // that keep a single-precision copy are read from it. Collective.
  void solve(double* x, int M, bool single = false);
  // Fronts whose U rows (p × n unknowns) hold at least this many 3 × 3 blocks keep a
  // single-precision copy from the next factorisation on (−1: none), as the block Cholesky's
  // lagged passes do (block_cholesky.hpp).
  void set_single_precision_from(long blocks) { single_from_ = blocks; }

  // After analyse, the same on every rank: the largest front (unknowns), the tree's depth, and
  // the flops of a factorisation summed along the tree's costliest path from a leaf to the root
  // (p³/3 + p²r + pr² for a front of p own and r other unknowns) and over all fronts.
  long largest_front() const { return largest_front_; }
  int depth() const { return depth_; }
  double critical_path_flops() const { return critical_path_flops_; }
  double total_flops() const { return total_flops_; }
  // The fronts this rank leads, and how many of them keep a single-precision copy (after
  // factorise).
  int fronts() const { return static_cast<int>(fronts_.size()); }
  int single_precision_fronts() const {
    int n = 0;
    for (const Front& f : fronts_) n += !f.single.empty();
    return n;
  }

 private:
  struct Front {
    int lo = 0, mid = 0, hi = 0;     // the node's ranks [lo, hi), its right child's leader mid
    std::vector<int> blocks;         // its own blocks (ascending), then the rest (ascending)
    int own = 0;                     // how many are its own
    std::vector<int> from_left, from_right;  // the front position of each child's block, in the child's order
    std::vector<double> F;           // 3f × 3f: U_oo, U_or and the update (upper triangles)
    DenseCholesky factor;            // of U_oo
    std::vector<float> single;       // U's first 3·own rows in single precision (ld 3·own), or empty
    std::vector<double> y;           // a solve's front vector, interleaved (M per unknown)
  };
  MPI_Comm comm_ = MPI_COMM_NULL;
  int rank_ = 0, size_ = 1;
  int leaf_blocks_ = 0;         // this rank's blocks
  long single_from_ = -1;
  std::vector<Front> fronts_;   // the nodes this rank leads, from the leaf's parent up
  int parent_leader_ = -1;      // whom this rank hands its last update to (−1 at the root)
  std::vector<int> up_order_;   // the blocks of that update, in its order
  long largest_front_ = 0;
  int depth_ = 0;
  double critical_path_flops_ = 0, total_flops_ = 0;
  std::vector<double> packed_, incoming_;  // upper triangles or interleaved vectors in transit
  std::vector<double> solution_;           // a solve's x over the blocks of an update

  // The update of `blocks` blocks, at (ld, column-major upper triangle), into incoming's
  // upper-triangle packing, and back into a front at the positions `to`.
  static void pack(const double* C, std::size_t ld, std::size_t blocks, std::vector<double>& out);
  static void add_packed(const std::vector<double>& in, const std::vector<int>& to, std::vector<double>& F,
                         std::size_t ld);
};

}  // namespace thicken
