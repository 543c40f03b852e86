#include "separator_tree.hpp"
#include "thicken/resistance_solver.hpp"
#include <petscsys.h>
#include <petscblaslapack.h>
#include <algorithm>
#include <cstring>

namespace thicken {

namespace {

enum Tag { kBlocks = 1, kFlops, kUpdate, kForward, kBackward };

struct Node {
  int lo, hi;
  int mid() const { return lo + (hi - lo) / 2; }
  bool leaf() const { return hi - lo == 1; }
};

// The nodes from the root down to rank r's leaf.
std::vector<Node> path_to(int r, int ranks) {
  std::vector<Node> path{{0, ranks}};
  while (!path.back().leaf()) {
    const Node n = path.back();
    path.push_back(r < n.mid() ? Node{n.lo, n.mid()} : Node{n.mid(), n.hi});
  }
  return path;
}

// The smallest node holding the ranks first … last.
Node node_of(int first, int last, int ranks) {
  Node n{0, ranks};
  while (!n.leaf()) {
    if (last < n.mid()) n = {n.lo, n.mid()};
    else if (first >= n.mid()) n = {n.mid(), n.hi};
    else break;
  }
  return n;
}

std::vector<int> receive_ints(MPI_Comm comm, int from, int tag) {
  MPI_Status status;
  MPI_Probe(from, tag, comm, &status);
  int count;
  MPI_Get_count(&status, MPI_INT, &count);
  std::vector<int> v(count);
  MPI_Recv(v.data(), count, MPI_INT, from, tag, comm, MPI_STATUS_IGNORE);
  return v;
}

}  // namespace

SeparatorTree::SeparatorTree(MPI_Comm comm) {
  MPI_Comm_dup(comm, &comm_);
  MPI_Comm_rank(comm_, &rank_);
  MPI_Comm_size(comm_, &size_);
}

SeparatorTree::~SeparatorTree() {
  if (comm_ != MPI_COMM_NULL) MPI_Comm_free(&comm_);
}

void SeparatorTree::analyse(const std::vector<int>& blocks, int count) {
  fronts_.clear();
  leaf_blocks_ = static_cast<int>(blocks.size());
  // Which ranks touch each block: the first and the last.
  // One reduction: the minimum of the ranks and of their negatives.
  std::vector<int> range(2 * static_cast<std::size_t>(count), size_);
  std::fill(range.begin() + count, range.end(), 1);
  for (int b : blocks) range[b] = rank_, range[count + b] = -rank_;
  MPI_Allreduce(MPI_IN_PLACE, range.data(), 2 * count, MPI_INT, MPI_MIN, comm_);
  const int* first = range.data();
  std::vector<int> last(count);
  for (int b = 0; b < count; ++b) last[b] = -range[count + b];
  const std::vector<Node> path = path_to(rank_, size_);
  std::size_t top = path.size() - 1;  // the highest node this rank leads
  while (top > 0 && path[top - 1].lo == rank_) --top;
  std::vector<int> current = blocks;  // the blocks of this rank's latest update, in its order
  double path_flops = 0;              // along the costliest path below that update
  int ok = 1;
  for (std::size_t k = path.size() - 1; k-- > top;) {
    const Node n = path[k];
    Front f;
    f.lo = n.lo, f.mid = n.mid(), f.hi = n.hi;
    const std::vector<int> right = receive_ints(comm_, f.mid, kBlocks);
    double right_flops;
    MPI_Recv(&right_flops, 1, MPI_DOUBLE, f.mid, kFlops, comm_, MPI_STATUS_IGNORE);
    std::vector<int> all = current;
    all.insert(all.end(), right.begin(), right.end());
    std::sort(all.begin(), all.end());
    all.erase(std::unique(all.begin(), all.end()), all.end());
    std::vector<int> rest;
    for (int b : all) {
      const Node owner = node_of(first[b], last[b], size_);
      if (owner.lo == n.lo && owner.hi == n.hi) f.blocks.push_back(b);
      else rest.push_back(b);
    }
    f.own = static_cast<int>(f.blocks.size());
    f.blocks.insert(f.blocks.end(), rest.begin(), rest.end());
    auto position = [&](int b) {
      const auto mine = std::lower_bound(f.blocks.begin(), f.blocks.begin() + f.own, b);
      if (mine != f.blocks.begin() + f.own && *mine == b) return static_cast<int>(mine - f.blocks.begin());
      return static_cast<int>(std::lower_bound(f.blocks.begin() + f.own, f.blocks.end(), b) - f.blocks.begin());
    };
    for (int b : current) f.from_left.push_back(position(b));
    for (int b : right) f.from_right.push_back(position(b));
    const double p = 3.0 * f.own, r = 3.0 * rest.size();
    const double flops = p * p * p / 3 + p * p * r + p * r * r;
    path_flops = std::max(path_flops, right_flops) + flops;
    total_flops_ += flops;
    largest_front_ = std::max(largest_front_, 3L * static_cast<long>(f.blocks.size()));
    f.F.assign(9 * f.blocks.size() * f.blocks.size(), 0.0);
    current = rest;
    fronts_.push_back(std::move(f));
  }
  up_order_ = current;
  parent_leader_ = top > 0 ? path[top - 1].lo : -1;
  if (parent_leader_ >= 0) {
    MPI_Send(current.data(), static_cast<int>(current.size()), MPI_INT, parent_leader_, kBlocks, comm_);
    MPI_Send(&path_flops, 1, MPI_DOUBLE, parent_leader_, kFlops, comm_);
  } else {
    ok = current.empty();
    critical_path_flops_ = path_flops;
  }
  for (int b : blocks)
    if (first[b] == last[b]) ok = 0;
  MPI_Allreduce(MPI_IN_PLACE, &ok, 1, MPI_INT, MPI_MIN, comm_);
  if (!ok) throw SolveError("separator tree: a separator block touched by one rank only");
  double totals[2] = {total_flops_, 0};
  long front = largest_front_;
  MPI_Allreduce(MPI_IN_PLACE, &front, 1, MPI_LONG, MPI_MAX, comm_);
  MPI_Allreduce(MPI_IN_PLACE, totals, 1, MPI_DOUBLE, MPI_SUM, comm_);
  MPI_Bcast(&critical_path_flops_, 1, MPI_DOUBLE, 0, comm_);
  largest_front_ = front, total_flops_ = totals[0];
  depth_ = 0;  // the right half is the larger, ⌈n/2⌉ ranks
  for (int n = size_; n > 1; n -= n / 2) ++depth_;
}

void SeparatorTree::pack(const double* C, std::size_t ld, std::size_t blocks, std::vector<double>& out) {
  const std::size_t n = 3 * blocks;
  out.resize(n * (n + 1) / 2);
  double* o = out.data();
  for (std::size_t j = 0; j < n; ++j)
    for (std::size_t i = 0; i <= j; ++i) *o++ = C[i + ld * j];
}

void SeparatorTree::add_packed(const std::vector<double>& in, const std::vector<int>& to, std::vector<double>& F,
                               std::size_t ld) {
  const std::size_t n = 3 * to.size();
  const double* v = in.data();
  for (std::size_t j = 0; j < n; ++j) {
    const std::size_t J = 3 * static_cast<std::size_t>(to[j / 3]) + j % 3;
    for (std::size_t i = 0; i <= j; ++i) {
      const std::size_t I = 3 * static_cast<std::size_t>(to[i / 3]) + i % 3;
      F[std::min(I, J) + ld * std::max(I, J)] += *v++;
    }
  }
}

std::string SeparatorTree::factorise(const double* part) {
  // Each update travels with a last entry that says whether a front below it failed: the
  // fronts above it are then not factorised, so that only the failing front is named.
  std::string failure;
  bool failed_below = false;
  pack(part, 3 * static_cast<std::size_t>(leaf_blocks_), leaf_blocks_, packed_);  // the leaf's update
  packed_.push_back(0.0);
  for (Front& f : fronts_) {
    const std::size_t n = 3 * f.blocks.size(), p = 3 * static_cast<std::size_t>(f.own), r = n - p;
    incoming_.resize(3 * f.from_right.size() * (3 * f.from_right.size() + 1) / 2 + 1);
    MPI_Recv(incoming_.data(), static_cast<int>(incoming_.size()), MPI_DOUBLE, f.mid, kUpdate, comm_,
             MPI_STATUS_IGNORE);
    failed_below = failed_below || !failure.empty() || incoming_.back() != 0;
    std::fill(f.F.begin(), f.F.end(), 0.0);
    if (!failed_below) {
      add_packed(packed_, f.from_left, f.F, n);
      add_packed(incoming_, f.from_right, f.F, n);
      // F = [F_oo F_or; · F_rr]: F_oo = U_ooᵀ U_oo, U_or = U_oo⁻ᵀ F_or, update F_rr − U_orᵀ U_or.
      const int bad = f.factor.factorise(static_cast<int>(p), f.F.data(), static_cast<int>(n));
      if (bad > 0)
        failure = "the separator's front of ranks " + std::to_string(f.lo) + "–" + std::to_string(f.hi - 1) + " (" +
                  std::to_string(n) + " unknowns) is not positive definite at its unknown " + std::to_string(bad - 1) +
                  " (a NaN or a negative drag)";
    }
    const bool ok = !failed_below && failure.empty();
    if (ok && r > 0) {
      double* Uor = f.F.data() + n * p;
      f.factor.solve_transposed(static_cast<int>(p), static_cast<int>(r), f.F.data(), static_cast<int>(n), Uor,
                                static_cast<int>(n));
      const PetscBLASInt rr = static_cast<PetscBLASInt>(r), pp = static_cast<PetscBLASInt>(p),
                         ld = static_cast<PetscBLASInt>(n);
      const double one = 1, minus_one = -1;
      BLASsyrk_("U", "T", &rr, &pp, &minus_one, Uor, &ld, &one, Uor + p, &ld);
    }
    // A single-precision copy of U's first p rows (U_oo, U_or) for the lagged passes.
    const bool keep_single = single_from_ >= 0 && static_cast<double>(p) * n / 9 >= static_cast<double>(single_from_);
    f.single.assign(keep_single && ok ? p * n : 0, 0.0f);
    for (std::size_t j = 0; j < n && !f.single.empty(); ++j)
      for (std::size_t i = 0; i < std::min(p, j + 1); ++i) f.single[i + p * j] = static_cast<float>(f.F[i + n * j]);
    pack(f.F.data() + p + n * p, n, f.blocks.size() - f.own, packed_);  // the update (zeros after a failure)
    if (!ok) std::fill(packed_.begin(), packed_.end(), 0.0);
    packed_.push_back(ok ? 0.0 : 1.0);
  }
  if (parent_leader_ >= 0)
    MPI_Send(packed_.data(), static_cast<int>(packed_.size()), MPI_DOUBLE, parent_leader_, kUpdate, comm_);
  return failure;
}

void SeparatorTree::solve(double* x, int M, bool single) {
  // Vectors are interleaved throughout (3M doubles per block, unknown by unknown), so a front's
  // rest is contiguous, in the order its parent expects.
  const std::size_t per_block = 3 * static_cast<std::size_t>(M);
  auto forward = [&](Front& f, std::size_t n, std::size_t p) {
    if (single && !f.single.empty()) front_forward(n, p, f.single.data(), p, f.y.data(), M);
    else front_forward(n, p, f.F.data(), n, f.y.data(), M);
  };
  auto backward = [&](Front& f, std::size_t n, std::size_t p) {
    if (single && !f.single.empty()) front_backward(n, p, f.single.data(), p, f.y.data(), M);
    else front_backward(n, p, f.F.data(), n, f.y.data(), M);
  };
  // Up: a front's vector is its children's sum; U_ooᵀ y_o = f_o, and f_r − U_orᵀ y_o goes up.
  const double* below = x;  // the left child's vector: the leaf's is x itself
  for (Front& f : fronts_) {
    const std::size_t n = 3 * f.blocks.size(), p = 3 * static_cast<std::size_t>(f.own);
    incoming_.resize(per_block * f.from_right.size());
    MPI_Recv(incoming_.data(), static_cast<int>(incoming_.size()), MPI_DOUBLE, f.mid, kForward, comm_,
             MPI_STATUS_IGNORE);
    f.y.assign(n * M, 0.0);
    auto add = [&](const double* v, const std::vector<int>& to) {
      for (std::size_t k = 0; k < to.size(); ++k) {
        double* into = f.y.data() + per_block * to[k];
        for (std::size_t e = 0; e < per_block; ++e) into[e] += v[per_block * k + e];
      }
    };
    add(below, f.from_left);
    add(incoming_.data(), f.from_right);
    forward(f, n, p);
    below = f.y.data() + p * M;
  }
  std::vector<double>& solution = solution_;  // x over the blocks of the latest update
  solution.resize(per_block * up_order_.size());
  if (parent_leader_ >= 0) {
    MPI_Send(below, static_cast<int>(solution.size()), MPI_DOUBLE, parent_leader_, kForward, comm_);
    MPI_Recv(solution.data(), static_cast<int>(solution.size()), MPI_DOUBLE, parent_leader_, kBackward, comm_,
             MPI_STATUS_IGNORE);
  }
  // Down: x_r is known, U_oo x_o = y_o − U_or x_r; the children get their blocks' x.
  for (std::size_t k = fronts_.size(); k-- > 0;) {
    Front& f = fronts_[k];
    const std::size_t n = 3 * f.blocks.size(), p = 3 * static_cast<std::size_t>(f.own);
    std::copy(solution.begin(), solution.end(), f.y.begin() + p * M);
    backward(f, n, p);
    auto take = [&](const std::vector<int>& from, std::vector<double>& out) {
      out.resize(per_block * from.size());
      for (std::size_t b = 0; b < from.size(); ++b)
        std::memcpy(out.data() + per_block * b, f.y.data() + per_block * from[b], per_block * sizeof(double));
    };
    take(f.from_right, incoming_);
    MPI_Send(incoming_.data(), static_cast<int>(incoming_.size()), MPI_DOUBLE, f.mid, kBackward, comm_);
    take(f.from_left, solution);
  }
  if (!fronts_.empty() || parent_leader_ >= 0)
    std::memcpy(x, solution.data(), per_block * leaf_blocks_ * sizeof(double));
}

}  // namespace thicken
