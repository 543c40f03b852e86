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
  std::vector<int> first(count, size_), last(count, -1);
  for (int b : blocks) first[b] = rank_, last[b] = rank_;
  MPI_Allreduce(MPI_IN_PLACE, first.data(), count, MPI_INT, MPI_MIN, comm_);
  MPI_Allreduce(MPI_IN_PLACE, last.data(), count, MPI_INT, MPI_MAX, comm_);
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
  depth_ = 0;
  for (int r = 0; r < size_; ++r) depth_ = std::max(depth_, static_cast<int>(path_to(r, size_).size()) - 1);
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
  std::string failure;
  pack(part, 3 * static_cast<std::size_t>(leaf_blocks_), leaf_blocks_, packed_);  // the leaf's update
  for (Front& f : fronts_) {
    const std::size_t n = 3 * f.blocks.size(), p = 3 * static_cast<std::size_t>(f.own), r = n - p;
    incoming_.resize(3 * f.from_right.size() * (3 * f.from_right.size() + 1) / 2);
    MPI_Recv(incoming_.data(), static_cast<int>(incoming_.size()), MPI_DOUBLE, f.mid, kUpdate, comm_, MPI_STATUS_IGNORE);
    std::fill(f.F.begin(), f.F.end(), 0.0);
    add_packed(packed_, f.from_left, f.F, n);
    add_packed(incoming_, f.from_right, f.F, n);
    // F = [F_oo F_or; · F_rr]: F_oo = U_ooᵀ U_oo, U_or = U_oo⁻ᵀ F_or, update F_rr − U_orᵀ U_or.
    const int bad = failure.empty() ? f.factor.factorise(static_cast<int>(p), f.F.data(), static_cast<int>(n)) : 0;
    if (bad > 0)
      failure = "the separator's front of ranks " + std::to_string(f.lo) + "–" + std::to_string(f.hi - 1) + " (" +
                std::to_string(n) + " unknowns) is not positive definite at its unknown " + std::to_string(bad - 1) +
                " (a NaN or a negative drag)";
    if (failure.empty() && r > 0) {
      double* Uor = f.F.data() + n * p;
      f.factor.solve_transposed(static_cast<int>(p), static_cast<int>(r), f.F.data(), static_cast<int>(n), Uor,
                                static_cast<int>(n));
      const PetscBLASInt rr = static_cast<PetscBLASInt>(r), pp = static_cast<PetscBLASInt>(p),
                         ld = static_cast<PetscBLASInt>(n);
      const double one = 1, minus_one = -1;
      BLASsyrk_("U", "T", &rr, &pp, &minus_one, Uor, &ld, &one, Uor + p, &ld);
    }
    pack(f.F.data() + p + n * p, n, f.blocks.size() - f.own, packed_);  // the update (zeros after a failure)
    if (!failure.empty()) std::fill(packed_.begin(), packed_.end(), 0.0);
  }
  if (parent_leader_ >= 0)
    MPI_Send(packed_.data(), static_cast<int>(packed_.size()), MPI_DOUBLE, parent_leader_, kUpdate, comm_);
  return failure;
}

void SeparatorTree::solve(double* x, int M) {
  const std::size_t per_block = 3 * static_cast<std::size_t>(M);
  // Up: each front's vector is its children's sums; U_ooᵀ y_o = f_o, and f_r −= U_orᵀ y_o goes up.
  // A child's vector travels interleaved (3M doubles per block, in the child's order).
  const double* below = x;  // the left child's vector: the leaf's is x itself
  for (Front& f : fronts_) {
    const std::size_t n = 3 * f.blocks.size(), p = 3 * static_cast<std::size_t>(f.own), r = n - p;
    incoming_.resize(per_block * f.from_right.size());
    MPI_Recv(incoming_.data(), static_cast<int>(incoming_.size()), MPI_DOUBLE, f.mid, kForward, comm_,
             MPI_STATUS_IGNORE);
    f.y.assign(n * M, 0.0);
    auto add = [&](const double* v, const std::vector<int>& to) {
      for (std::size_t k = 0; k < to.size(); ++k)
        for (int a = 0; a < 3; ++a)
          for (int c = 0; c < M; ++c) f.y[3 * static_cast<std::size_t>(to[k]) + a + n * c] += v[per_block * k + M * a + c];
    };
    add(below, f.from_left);
    add(incoming_.data(), f.from_right);
    f.factor.solve_transposed(static_cast<int>(p), M, f.F.data(), static_cast<int>(n), f.y.data(), static_cast<int>(n));
    if (r > 0) {
      const PetscBLASInt rr = static_cast<PetscBLASInt>(r), pp = static_cast<PetscBLASInt>(p),
                         ld = static_cast<PetscBLASInt>(n), m = M;
      const double one = 1, minus_one = -1;
      BLASgemm_("T", "N", &rr, &m, &pp, &minus_one, f.F.data() + n * p, &ld, f.y.data(), &ld, &one, f.y.data() + p, &ld);
    }
    packed_.resize(per_block * (f.blocks.size() - f.own));
    for (std::size_t k = f.own; k < f.blocks.size(); ++k)
      for (int a = 0; a < 3; ++a)
        for (int c = 0; c < M; ++c) packed_[per_block * (k - f.own) + M * a + c] = f.y[3 * k + a + n * c];
    below = packed_.data();
  }
  std::vector<double>& solution = solution_;  // x over the blocks of the latest update, interleaved
  if (parent_leader_ >= 0) {
    MPI_Send(below, static_cast<int>(per_block * up_order_.size()), MPI_DOUBLE, parent_leader_, kForward, comm_);
    solution.resize(per_block * up_order_.size());
    MPI_Recv(solution.data(), static_cast<int>(solution.size()), MPI_DOUBLE, parent_leader_, kBackward, comm_,
             MPI_STATUS_IGNORE);
  }
  // Down: x_r is known, U_oo x_o = y_o − U_or x_r; the children get their blocks' x.
  for (std::size_t k = fronts_.size(); k-- > 0;) {
    Front& f = fronts_[k];
    const std::size_t n = 3 * f.blocks.size(), p = 3 * static_cast<std::size_t>(f.own), r = n - p;
    for (std::size_t b = f.own; b < f.blocks.size(); ++b)
      for (int a = 0; a < 3; ++a)
        for (int c = 0; c < M; ++c) f.y[3 * b + a + n * c] = solution[per_block * (b - f.own) + M * a + c];
    if (r > 0) {
      const PetscBLASInt rr = static_cast<PetscBLASInt>(r), pp = static_cast<PetscBLASInt>(p),
                         ld = static_cast<PetscBLASInt>(n), m = M;
      const double one = 1, minus_one = -1;
      BLASgemm_("N", "N", &pp, &m, &rr, &minus_one, f.F.data() + n * p, &ld, f.y.data() + p, &ld, &one, f.y.data(), &ld);
    }
    f.factor.solve(static_cast<int>(p), M, f.F.data(), static_cast<int>(n), f.y.data(), static_cast<int>(n));
    auto take = [&](const std::vector<int>& from, std::vector<double>& out) {
      out.resize(per_block * from.size());
      for (std::size_t b = 0; b < from.size(); ++b)
        for (int a = 0; a < 3; ++a)
          for (int c = 0; c < M; ++c) out[per_block * b + M * a + c] = f.y[3 * static_cast<std::size_t>(from[b]) + a + n * c];
    };
    take(f.from_right, incoming_);
    MPI_Send(incoming_.data(), static_cast<int>(incoming_.size()), MPI_DOUBLE, f.mid, kBackward, comm_);
    take(f.from_left, solution);
  }
  if (!solution.empty()) std::memcpy(x, solution.data(), per_block * leaf_blocks_ * sizeof(double));
}

}  // namespace thicken
