#include "thicken/spatial_domain.hpp"
#include "thicken/held_signals.hpp"
#include "thicken/stages.hpp"
#include <metis.h>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <set>
#include <string>
#include <unordered_map>

namespace thicken {

namespace {

// A particle in messages: id, x, y, radius, ψ, Ũx, Ũy, W̃, then 3 per carried field.
constexpr int kParticleWords = 8;
// A contact spring in messages: id_a, id_b, ξ^t, ξ^r.
constexpr int kSpringWords = 6;

void put_particle(std::vector<double>& b, const Particles& p, int i,
                  const std::vector<std::vector<double>*>& fields) {
  b.insert(b.end(), {double(p.id[i]), p.pos[i].x(), p.pos[i].y(), p.radius[i], p.psi[i], p.U[i].x(),
                     p.U[i].y(), p.W[i]});
  for (const auto* f : fields)
    for (int c = 0; c < 3; ++c) b.push_back(static_cast<std::size_t>(3 * i + c) < f->size() ? (*f)[3 * i + c] : 0.0);
}

// Appends the particle at b[k...] to p (and the fields); returns the next offset.
std::size_t take_particle(const std::vector<double>& b, std::size_t k, Particles& p,
                          const std::vector<std::vector<double>*>& fields) {
  const int i = p.size();
  p.resize(i + 1);
  p.id[i] = static_cast<std::int64_t>(b[k]);
  p.pos[i] = Vec2(b[k + 1], b[k + 2]);
  p.radius[i] = b[k + 3];
  p.psi[i] = b[k + 4];
  p.U[i] = Vec2(b[k + 5], b[k + 6]);
  p.W[i] = b[k + 7];
  k += kParticleWords;
  for (auto* f : fields) {
    f->resize(3 * (i + 1), 0.0);
    for (int c = 0; c < 3; ++c) (*f)[3 * i + c] = b[k++];
  }
  return k;
}

// Reorders particles [first, size) and the fields by the permutation `order` of that range.
void permute(Particles& p, int first, const std::vector<int>& order,
             const std::vector<std::vector<double>*>& fields) {
  const Particles old = p;
  std::vector<std::vector<double>> old_fields;
  for (const auto* f : fields) old_fields.push_back(*f);
  for (std::size_t k = 0; k < order.size(); ++k) {
    const int to = first + static_cast<int>(k), from = first + order[k];
    p.copy_from(to, old, from);
    for (std::size_t m = 0; m < fields.size(); ++m)
      for (int c = 0; c < 3; ++c) (*fields[m])[3 * to + c] = old_fields[m][3 * from + c];
  }
}

// Sorts particles [first, size) by id; returns the permutation applied (new k ← old order[k]).
std::vector<int> sort_by_id(Particles& p, int first, const std::vector<std::vector<double>*>& fields) {
  std::vector<int> order(p.size() - first);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return p.id[first + a] < p.id[first + b]; });
  permute(p, first, order, fields);
  return order;
}

void truncate(Particles& p, int n) {
  p.id.resize(n);
  p.pos.resize(n);
  p.radius.resize(n);
  p.psi.resize(n);
  p.U.resize(n);
  p.W.resize(n);
}

}  // namespace

std::vector<double> gather_to_root(MPI_Comm comm, const std::vector<double>& mine, std::vector<int>* counts) {
  int rank = 0, size = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  int n = static_cast<int>(mine.size());
  std::vector<int> lengths(size, 0), offsets(size, 0);
  MPI_Gather(&n, 1, MPI_INT, lengths.data(), 1, MPI_INT, 0, comm);
  for (int r = 1; r < size; ++r) offsets[r] = offsets[r - 1] + lengths[r - 1];
  std::vector<double> all(rank == 0 ? offsets.back() + lengths.back() : 0);
  MPI_Gatherv(mine.data(), n, MPI_DOUBLE, all.data(), lengths.data(), offsets.data(), MPI_DOUBLE, 0, comm);
  if (counts) *counts = lengths;
  return all;
}

SpatialDomain::SpatialDomain(MPI_Comm comm, const Params& prm)
    : comm_(comm), range_(prm.h_cut + prm.pair_skin), balance_tolerance_(prm.balance_tolerance),
      mode_(prm.partition) {
  MPI_Comm_rank(comm_, &rank_);
  MPI_Comm_size(comm_, &size_);
  send_.resize(size_);
  recv_.resize(size_);
}

double SpatialDomain::sum(double x) const {
  StageScope stage(Stage::comm);
  ++stats_.collectives;
  MPI_Allreduce(MPI_IN_PLACE, &x, 1, MPI_DOUBLE, MPI_SUM, comm_);
  return x;
}

double SpatialDomain::max(double x) const {
  StageScope stage(Stage::comm);
  ++stats_.collectives;
  MPI_Allreduce(MPI_IN_PLACE, &x, 1, MPI_DOUBLE, MPI_MAX, comm_);
  return x;
}

void SpatialDomain::sum(double* x, int n) const {
  StageScope stage(Stage::comm);
  ++stats_.collectives;
  MPI_Allreduce(MPI_IN_PLACE, x, n, MPI_DOUBLE, MPI_SUM, comm_);
}

void SpatialDomain::max(double* x, int n) const {
  StageScope stage(Stage::comm);
  ++stats_.collectives;
  MPI_Allreduce(MPI_IN_PLACE, x, n, MPI_DOUBLE, MPI_MAX, comm_);
}

bool SpatialDomain::any(bool x) const {
  StageScope stage(Stage::comm);
  int v = x ? 1 : 0;
  ++stats_.collectives;
  MPI_Allreduce(MPI_IN_PLACE, &v, 1, MPI_INT, MPI_MAX, comm_);
  return v != 0;
}

int SpatialDomain::cell_of(const Box& box, const Vec2& r) const {
  const int cx = std::clamp(static_cast<int>(r.x() / (box.Lx / cells_x_)), 0, cells_x_ - 1);
  const int cy = std::clamp(static_cast<int>(r.y() / (box.Ly / cells_y_)), 0, cells_y_ - 1);
  return cy * cells_x_ + cx;
}

int SpatialDomain::owner_of(const Box& box, const Vec2& r) const {
  if (uses_cells()) return cell_owner_[cell_of(box, r)];
  const auto it = std::upper_bound(cuts_.begin() + 1, cuts_.end() - 1, r.y());
  return static_cast<int>(it - (cuts_.begin() + 1));
}

double SpatialDomain::reach(const Particles& p) const {
  double a_max = 0;
  for (int i = 0; i < p.owned(); ++i) a_max = std::max(a_max, p.radius[i]);
  return 2 * max(a_max) + range_;
}

// Calls visit(cell) for every cell that holds points within `reach` of the column range
// [x_lo, x_hi] of row cy, across the Lees–Edwards boundary with its current shift (the rows
// above the top are row 0 seen shifted by +Δx, as in the cell list of pairs.cpp).
template <class Visit>
void for_cells_near(const Box& box, int nx, int ny, int cy, double x_lo, double x_hi, double reach, Visit visit) {
  const double cw = box.Lx / nx;
  for (int dy = -1; dy <= 1; ++dy) {
    int row = cy + dy;
    double shift = 0;
    if (row >= ny) row -= ny, shift = box.offset();
    if (row < 0) row += ny, shift = -box.offset();
    const int lo = static_cast<int>(std::floor((x_lo - shift - reach) / cw));
    const int hi = static_cast<int>(std::floor((x_hi - shift + reach) / cw));
    for (int k = 0; k < std::min(hi - lo + 1, nx); ++k) visit(row * nx + ((lo + k) % nx + nx) % nx);
  }
}

bool SpatialDomain::near(const Box& box, const Vec2& r, int rank, double reach) const {
  if (uses_cells()) {
    bool found = false;
    const int cy = cell_of(box, r) / cells_x_;
    for_cells_near(box, cells_x_, cells_y_, cy, r.x(), r.x(), reach, [&](int c) { found = found || cell_owner_[c] == rank; });
    return found;
  }
  // Periodic distance in y from y to the slab [cuts_[r], cuts_[r+1]); the x shift of the
  // Lees–Edwards images does not change it.
  const double Ly = cuts_.back(), lo = cuts_[rank], hi = cuts_[rank + 1];
  for (double image : {r.y() - Ly, r.y(), r.y() + Ly})
    if (image > lo - reach && image < hi + reach) return true;
  return false;
}

void SpatialDomain::metis_cells(const Box& box, const Particles& p, double reach) {
  cells_x_ = std::max(1, static_cast<int>(box.Lx / reach));
  cells_y_ = std::max(1, static_cast<int>(box.Ly / reach));
  const int n = cells_x_ * cells_y_;
  if (n < size_)
    throw DomainError("too many MPI ranks for this box: " + std::to_string(size_) + " ranks but only " +
                      std::to_string(n) + " cells of one pair reach (" + std::to_string(reach) +
                      "); use at most " + std::to_string(n) + " ranks, or a larger -N");
  cell_owner_.assign(n, 0);
  cuts_.clear();
  // Vertex weights: 1 + particles in the cell (every rank's, summed); edges: cells within
  // one reach, across the Lees–Edwards boundary at the current offset, made symmetric.
  std::vector<idx_t> weight(n, 0);
  for (int i = 0; i < p.owned(); ++i) ++weight[cell_of(box, p.pos[i])];
  {
    StageScope stage(Stage::comm);
    ++stats_.collectives;
    MPI_Allreduce(MPI_IN_PLACE, weight.data(), n, MPI_INT32_T, MPI_SUM, comm_);
  }
  for (idx_t& w : weight) w += 1;
  if (size_ == 1) return;
  const double cw = box.Lx / cells_x_;
  std::vector<std::set<idx_t>> adjacent(n);
  for (int c = 0; c < n; ++c) {
    const int cx = c % cells_x_, cy = c / cells_x_;
    for_cells_near(box, cells_x_, cells_y_, cy, cx * cw, (cx + 1) * cw, 0.5 * cw, [&](int d) {
      if (d == c) return;
      adjacent[c].insert(d);
      adjacent[d].insert(c);
    });
  }
  std::vector<idx_t> xadj(1, 0), adjncy;
  for (const auto& a : adjacent) {
    adjncy.insert(adjncy.end(), a.begin(), a.end());
    xadj.push_back(static_cast<idx_t>(adjncy.size()));
  }
  idx_t vertices = n, constraints = 1, parts = size_, cut = 0;
  idx_t options[METIS_NOPTIONS];
  METIS_SetDefaultOptions(options);
  options[METIS_OPTION_SEED] = 1;  // the same partition on every rank and every run
  std::vector<idx_t> part(n, 0);
  // Recursive bisection: each bisection of ranks [lo, hi) splits at lo + (hi − lo)/2, as the
  // separator tree does (solver/separator_tree.hpp), so that its nodes are compact regions.
  int status;
  {
    const MetisCallSignals guard;  // METIS would catch SIGTERM and leave its handler one-shot (held_signals.hpp)
    status = METIS_PartGraphRecursive(&vertices, &constraints, xadj.data(), adjncy.data(), weight.data(), nullptr,
                                      nullptr, &parts, nullptr, nullptr, options, &cut, part.data());
  }
  if (status != METIS_OK) throw DomainError("METIS could not partition the cell graph (status " + std::to_string(status) + ")");
  for (int c = 0; c < n; ++c) cell_owner_[c] = static_cast<int>(part[c]);
}

void SpatialDomain::partition_anew(const Box& box, const Particles& p, double reach) {
  const bool slabs_fit = box.Ly / size_ >= reach;
  if (mode_ == "metis" || (mode_ == "auto" && !slabs_fit)) {
    metis_cells(box, p, reach);
    return;
  }
  if (!slabs_fit)
    throw DomainError("too many MPI ranks for this box: " + std::to_string(size_) + " slabs of height " +
                      std::to_string(box.Ly / size_) + " are thinner than the pair reach " + std::to_string(reach) +
                      " (2 a_max + h_cut + pair_skin); use at most " + std::to_string(static_cast<int>(box.Ly / reach)) +
                      " ranks, a larger -N, or -partition metis");
  cell_owner_.clear();
  equal_count_cuts(p, box.Ly);
}

std::vector<double> SpatialDomain::partition() const {
  if (!uses_cells()) return cuts_;
  std::vector<double> out = {-double(cells_x_), -double(cells_y_)};
  out.insert(out.end(), cell_owner_.begin(), cell_owner_.end());
  return out;
}

void SpatialDomain::set_partition(const std::vector<double>& saved) {
  if (!saved.empty() && saved[0] < 0) {
    cells_x_ = static_cast<int>(-saved[0]);
    cells_y_ = static_cast<int>(-saved[1]);
    cell_owner_.assign(saved.begin() + 2, saved.end());
    cuts_.clear();
  } else {
    cuts_ = saved;
    cell_owner_.clear();
  }
}

double SpatialDomain::imbalance(const Particles& p) const {
  const double n = p.owned();
  const double total = sum(n), largest = max(n);
  return total > 0 ? largest / (total / size_) : 1.0;
}

void SpatialDomain::equal_count_cuts(const Particles& p, double Ly) {
  // Every y on every rank, sorted: the cuts sit halfway between the particles that split
  // the count evenly. Deterministic for a given configuration, whatever the rank count.
  int n = p.owned();
  std::vector<int> counts(size_), offsets(size_, 0);
  {
    StageScope stage(Stage::comm);
    ++stats_.collectives;
    MPI_Allgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, comm_);
  }
  for (int r = 1; r < size_; ++r) offsets[r] = offsets[r - 1] + counts[r - 1];
  const int total = offsets.back() + counts.back();
  std::vector<double> mine(n), all(total);
  for (int i = 0; i < n; ++i) mine[i] = p.pos[i].y();
  {
    StageScope stage(Stage::comm);
    ++stats_.collectives;
    MPI_Allgatherv(mine.data(), n, MPI_DOUBLE, all.data(), counts.data(), offsets.data(), MPI_DOUBLE, comm_);
  }
  std::sort(all.begin(), all.end());
  cuts_.assign(size_ + 1, 0.0);
  cuts_[size_] = Ly;
  for (int r = 1; r < size_; ++r) {
    const std::size_t k = static_cast<std::size_t>(r) * total / size_;
    cuts_[r] = k == 0 ? 0.0 : 0.5 * (all[k - 1] + all[k]);
  }
}

std::vector<std::vector<double>> SpatialDomain::exchange(const std::vector<std::vector<double>>& out) const {
  StageScope stage(Stage::comm);
  std::vector<int> send_counts(size_), recv_counts(size_), send_offsets(size_, 0), recv_offsets(size_, 0);
  for (int r = 0; r < size_; ++r) {
    send_counts[r] = static_cast<int>(out[r].size());
    if (r != rank_ && send_counts[r] > 0) ++stats_.messages, stats_.bytes += sizeof(double) * send_counts[r];
  }
  stats_.collectives += 2;  // the counts, then the data
  MPI_Alltoall(send_counts.data(), 1, MPI_INT, recv_counts.data(), 1, MPI_INT, comm_);
  for (int r = 1; r < size_; ++r) {
    send_offsets[r] = send_offsets[r - 1] + send_counts[r - 1];
    recv_offsets[r] = recv_offsets[r - 1] + recv_counts[r - 1];
  }
  std::vector<double> sendbuf, recvbuf(recv_offsets.back() + recv_counts.back());
  for (const auto& b : out) sendbuf.insert(sendbuf.end(), b.begin(), b.end());
  MPI_Alltoallv(sendbuf.data(), send_counts.data(), send_offsets.data(), MPI_DOUBLE, recvbuf.data(),
                recv_counts.data(), recv_offsets.data(), MPI_DOUBLE, comm_);
  std::vector<std::vector<double>> in(size_);
  for (int r = 0; r < size_; ++r)
    in[r].assign(recvbuf.begin() + recv_offsets[r], recvbuf.begin() + recv_offsets[r] + recv_counts[r]);
  return in;
}

void SpatialDomain::link_ghosts(Particles& p, const std::vector<int>& ghost_owner) {
  // Each rank tells the owners which ghosts it holds (ids, in its slot order); the owners
  // answer every refresh with those particles in that order.
  const int owned = p.owned();
  std::vector<std::vector<double>> ask(size_);
  for (auto& r : recv_) r.clear();
  for (int g = 0; g < p.ghosts; ++g) {
    ask[ghost_owner[g]].push_back(double(p.id[owned + g]));
    recv_[ghost_owner[g]].push_back(owned + g);
  }
  const auto asked = exchange(ask);
  std::unordered_map<std::int64_t, int> local;
  for (int i = 0; i < owned; ++i) local.emplace(p.id[i], i);
  for (int r = 0; r < size_; ++r) {
    send_[r].clear();
    for (double id : asked[r]) {
      const auto it = local.find(static_cast<std::int64_t>(id));
      if (it == local.end())
        throw DomainError("rank " + std::to_string(r) + " asked for particle " +
                          std::to_string(static_cast<std::int64_t>(id)) + ", not owned by rank " +
                          std::to_string(rank_));
      send_[r].push_back(it->second);
    }
  }
  ghost_count_ = p.ghosts;
  // Contiguous PETSc rows: rank r owns [offset_r, offset_r + owned_r).
  long long n = owned, offset = 0;
  {
    StageScope stage(Stage::comm);
    ++stats_.collectives;
    MPI_Exscan(&n, &offset, 1, MPI_LONG_LONG, MPI_SUM, comm_);
  }
  if (rank_ == 0) offset = 0;
  std::vector<double> rows(p.size(), 0.0);
  for (int i = 0; i < owned; ++i) rows[i] = double(offset + i);
  refresh(rows.data(), 1);
  rows_.assign(p.size(), 0);
  for (int i = 0; i < p.size(); ++i) rows_[i] = static_cast<std::int64_t>(rows[i]);
}

void SpatialDomain::refresh(double* data, int stride) const {
  if (size_ == 1) return;
  StageScope stage(Stage::comm);
  constexpr int kTag = 7301;  // no other point-to-point message travels on comm_
  std::size_t out_total = 0, in_total = 0;
  for (int r = 0; r < size_; ++r) out_total += send_[r].size(), in_total += recv_[r].size();
  refresh_out_.resize(stride * out_total);
  refresh_in_.resize(stride * in_total);
  refresh_requests_.clear();
  refresh_requests_.reserve(2 * static_cast<std::size_t>(size_));
  double* in = refresh_in_.data();
  for (int r = 0; r < size_; ++r) {
    const int count = stride * static_cast<int>(recv_[r].size());
    if (count == 0) continue;
    refresh_requests_.emplace_back();
    MPI_Irecv(in, count, MPI_DOUBLE, r, kTag, comm_, &refresh_requests_.back());
    in += count;
  }
  double* out = refresh_out_.data();
  for (int r = 0; r < size_; ++r) {
    if (send_[r].empty()) continue;
    double* const start = out;
    for (int i : send_[r]) out = std::copy(data + stride * i, data + stride * (i + 1), out);
    refresh_requests_.emplace_back();
    ++stats_.messages;
    stats_.bytes += sizeof(double) * static_cast<double>(out - start);
    MPI_Isend(start, static_cast<int>(out - start), MPI_DOUBLE, r, kTag, comm_, &refresh_requests_.back());
  }
  MPI_Waitall(static_cast<int>(refresh_requests_.size()), refresh_requests_.data(), MPI_STATUSES_IGNORE);
  in = refresh_in_.data();
  for (int r = 0; r < size_; ++r)
    for (int slot : recv_[r]) {
      std::copy(in, in + stride, data + stride * slot);
      in += stride;
    }
}

void SpatialDomain::refresh_ghosts(Particles& p) const {
  if (size_ == 1) return;  // no ghosts: nothing to pack or exchange every step
  std::vector<double>& b = ghost_fields_;
  b.resize(3 * static_cast<std::size_t>(p.size()));
  for (int i = 0; i < p.size(); ++i) {
    b[3 * i] = p.pos[i].x();
    b[3 * i + 1] = p.pos[i].y();
    b[3 * i + 2] = p.psi[i];
  }
  refresh(b.data(), 3);
  for (int i = p.owned(); i < p.size(); ++i) {
    p.pos[i] = Vec2(b[3 * i], b[3 * i + 1]);
    p.psi[i] = b[3 * i + 2];
  }
}

void SpatialDomain::refresh_field(std::vector<double>& v) const { refresh(v.data(), 3); }

void SpatialDomain::rebuild(State& s, const std::vector<std::vector<double>*>& fields) {
  Particles& p = s.particles;
  const SpringHistory history_before = s.pairs.history(p);
  const int owned_before = p.owned();
  // Drop the ghosts; they are renewed below.
  truncate(p, owned_before);
  p.ghosts = 0;
  for (auto* f : fields) f->resize(3 * owned_before, 0.0);
  const double reach_now = reach(p);

  if ((cuts_.empty() && !uses_cells()) || imbalance(p) > 1 + balance_tolerance_) partition_anew(s.box, p, reach_now);

  // Migration: particles to their slab's owner, each with the springs of its contacts.
  std::vector<int> dest(owned_before);
  for (int i = 0; i < owned_before; ++i) dest[i] = owner_of(s.box, p.pos[i]);
  std::vector<std::vector<double>> parts(size_), springs(size_);
  std::unordered_map<std::int64_t, int> local;
  for (int i = 0; i < owned_before; ++i) local.emplace(p.id[i], i);
  for (int i = 0; i < owned_before; ++i)
    if (dest[i] != rank_) {
      put_particle(parts[dest[i]], p, i, fields);
      ++migrated_;
    }
  for (const auto& [key, sp] : history_before) {
    const std::int64_t a = static_cast<std::int64_t>(key >> 32), b = static_cast<std::int64_t>(key & 0xffffffffu);
    for (std::int64_t id : {a, b}) {
      const auto it = local.find(id);
      if (it == local.end() || dest[it->second] == rank_) continue;
      springs[dest[it->second]].insert(springs[dest[it->second]].end(),
                                       {double(a), double(b), sp.xi_t.x(), sp.xi_t.y(), sp.xi_r.x(), sp.xi_r.y()});
    }
  }
  // Keep those that stay, then append the arrivals.
  std::vector<int> stay;
  for (int i = 0; i < owned_before; ++i)
    if (dest[i] == rank_) stay.push_back(i);
  permute(p, 0, stay, fields);
  truncate(p, static_cast<int>(stay.size()));
  for (auto* f : fields) f->resize(3 * stay.size());
  const auto arrived = exchange(parts);
  const auto arrived_springs = exchange(springs);
  for (const auto& b : arrived)
    for (std::size_t k = 0; k < b.size();) k = take_particle(b, k, p, fields);
  SpringHistory history = history_before;
  for (const auto& b : arrived_springs)
    for (std::size_t k = 0; k + kSpringWords <= b.size(); k += kSpringWords) {
      ContactSprings sp;
      sp.xi_t = Vec2(b[k + 2], b[k + 3]);
      sp.xi_r = Vec2(b[k + 4], b[k + 5]);
      history.emplace(pair_key(static_cast<std::int64_t>(b[k]), static_cast<std::int64_t>(b[k + 1])), sp);
    }
  sort_by_id(p, 0, fields);

  // Ghosts: every owned particle within the reach of another slab goes there.
  std::vector<std::vector<double>> ghosts_out(size_);
  for (int r = 0; r < size_; ++r) {
    if (r == rank_) continue;
    for (int i = 0; i < p.size(); ++i)
      if (near(s.box, p.pos[i], r, reach_now)) put_particle(ghosts_out[r], p, i, {});
  }
  const auto ghosts_in = exchange(ghosts_out);
  const int owned = p.size();
  std::vector<int> ghost_owner;
  for (int r = 0; r < size_; ++r)
    for (std::size_t k = 0; k < ghosts_in[r].size(); k += kParticleWords) {
      take_particle(ghosts_in[r], k, p, {});
      ghost_owner.push_back(r);
    }
  p.ghosts = p.size() - owned;
  {
    const std::vector<int> order = sort_by_id(p, owned, {});
    std::vector<int> sorted_owner(order.size());
    for (std::size_t k = 0; k < order.size(); ++k) sorted_owner[k] = ghost_owner[order[k]];
    ghost_owner.swap(sorted_owner);
  }
  for (auto* f : fields) f->resize(3 * p.size(), 0.0);
  link_ghosts(p, ghost_owner);
  s.pairs.build(s.box, p, 0.5 * (reach_now - range_), history);
}

void SpatialDomain::distribute(const State& whole, State& local, const std::vector<int>& owner,
                            const std::vector<double>& partition,
                            const std::vector<std::vector<double>*>& fields) {
  const Particles& w = whole.particles;
  local.box = whole.box;
  local.time = whole.time;
  local.step = whole.step;
  const double a_max = *std::max_element(w.radius.begin(), w.radius.end());
  const double reach_now = 2 * a_max + range_;
  const bool saved = !partition.empty() && static_cast<int>(owner.size()) == w.size();
  if (saved) {
    set_partition(partition);
  } else {
    // A new partition of the whole system (each rank holds all of it: rank 0's view decides).
    Particles all = w;
    all.ghosts = 0;
    partition_anew(whole.box, rank_ == 0 ? all : Particles{}, reach_now);
  }
  auto owner_at = [&](int i) { return saved ? owner[i] : owner_of(whole.box, w.pos[i]); };

  // Owned particles (whole is in id order, so they are too), then the ghosts the pairs need
  // and those within reach, in id order.
  std::vector<std::vector<double>> whole_fields;
  for (const auto* f : fields) whole_fields.push_back(*f);
  Particles& p = local.particles;
  p = Particles{};
  std::vector<int> index_of(w.size(), -1), ghost_owner;
  auto take = [&](int i, bool with_fields) {
    index_of[i] = p.size();
    p.resize(p.size() + 1);
    const int k = p.size() - 1;
    p.copy_from(k, w, i);
    for (std::size_t m = 0; m < fields.size(); ++m) {
      fields[m]->resize(3 * p.size(), 0.0);
      for (int c = 0; c < 3; ++c)
        (*fields[m])[3 * k + c] = with_fields && whole_fields[m].size() >= static_cast<std::size_t>(3 * w.size())
                                      ? whole_fields[m][3 * i + c] : 0.0;
    }
  };
  for (int i = 0; i < w.size(); ++i)
    if (owner_at(i) == rank_) take(i, true);
  const int owned = p.size();
  const auto& wp = whole.pairs.pairs();
  std::vector<char> ghost(w.size(), 0);
  for (const Pair& q : wp) {
    const bool oi = owner_at(q.i) == rank_, oj = owner_at(q.j) == rank_;
    if (oi && !oj) ghost[q.j] = 1;
    if (oj && !oi) ghost[q.i] = 1;
  }
  for (int i = 0; i < w.size(); ++i)
    if (owner_at(i) != rank_ && (ghost[i] || near(whole.box, w.pos[i], rank_, reach_now))) {
      take(i, false);
      ghost_owner.push_back(owner_at(i));
    }
  p.ghosts = p.size() - owned;
  link_ghosts(p, ghost_owner);

  // The pairs touching owned particles, in canonical order; their rebuild bookkeeping.
  std::vector<Pair> pairs;
  for (const Pair& q : wp) {
    if (index_of[q.i] < 0 || index_of[q.j] < 0) continue;
    if (index_of[q.i] >= owned && index_of[q.j] >= owned) continue;
    Pair l = q;
    l.i = index_of[q.i];
    l.j = index_of[q.j];
    pairs.push_back(l);
  }
  canonical_order(p, pairs);
  std::vector<Vec2> moved;
  const auto& wm = whole.pairs.moved();
  if (wm.size() == static_cast<std::size_t>(w.size())) {
    moved.assign(p.size(), Vec2::Zero());
    for (int i = 0; i < w.size(); ++i)
      if (index_of[i] >= 0 && index_of[i] < owned) moved[index_of[i]] = wm[i];
  }
  local.pairs.restore(std::move(pairs), std::move(moved), whole.pairs.strain_at_build(),
                      whole.pairs.rebuilds(), a_max);
}

namespace {

// A gathered pair: id_i, id_j, contact flag, ξ^t, ξ^r, then the contact record if any.
constexpr int kPairWords = 7;
// The record: has-record flag, δ, |F^n|, F^t, F^r, ξ^t, ξ^r, torques, μ_s, μ_r, caps.
constexpr int kRecordWords = 17;

void put_record(std::vector<double>& b, const ContactRecord* r) {
  if (!r) {
    b.insert(b.end(), kRecordWords, 0.0);
    return;
  }
  b.insert(b.end(), {1.0, r->delta, r->fn, r->Ft.x(), r->Ft.y(), r->Fr.x(), r->Fr.y(), r->xi_t.x(), r->xi_t.y(),
                     r->xi_r.x(), r->xi_r.y(), r->torque_i, r->torque_j, r->mu_s, r->mu_r,
                     r->sliding_capped ? 1.0 : 0.0, r->rolling_capped ? 1.0 : 0.0});
}

ContactRecord take_record(const double* b, int pair) {
  ContactRecord r;
  r.pair = pair;
  r.delta = b[1];
  r.fn = b[2];
  r.Ft = Vec2(b[3], b[4]);
  r.Fr = Vec2(b[5], b[6]);
  r.xi_t = Vec2(b[7], b[8]);
  r.xi_r = Vec2(b[9], b[10]);
  r.torque_i = b[11];
  r.torque_j = b[12];
  r.mu_s = b[13];
  r.mu_r = b[14];
  r.sliding_capped = b[15] != 0;
  r.rolling_capped = b[16] != 0;
  return r;
}

// This rank's owned particles as gathered: the particle words, the displacement since the
// pair list was built, then 3 words per field.
std::vector<double> owned_words(const State& local, const std::vector<const std::vector<double>*>& fields) {
  const Particles& p = local.particles;
  const auto& moved = local.pairs.moved();
  std::vector<double> mine;
  for (int i = 0; i < p.owned(); ++i) {
    mine.insert(mine.end(), {double(p.id[i]), p.pos[i].x(), p.pos[i].y(), p.radius[i], p.psi[i], p.U[i].x(),
                             p.U[i].y(), p.W[i]});
    mine.push_back(moved.size() > static_cast<std::size_t>(i) ? moved[i].x() : 0.0);
    mine.push_back(moved.size() > static_cast<std::size_t>(i) ? moved[i].y() : 0.0);
    for (const auto* f : fields)
      for (int c = 0; c < 3; ++c) mine.push_back(f->size() > static_cast<std::size_t>(3 * i + c) ? (*f)[3 * i + c] : 0.0);
  }
  return mine;
}

// The pairs this rank counts, with their contact records (contacts: an evaluation's, or none).
std::vector<double> counted_pair_words(const State& local, const std::vector<ContactRecord>* contacts) {
  const Particles& p = local.particles;
  const auto& lp = local.pairs.pairs();
  std::vector<int> record_of(lp.size(), -1);
  if (contacts)
    for (std::size_t c = 0; c < contacts->size(); ++c) record_of[(*contacts)[c].pair] = int(c);
  std::vector<double> pairs;
  for (std::size_t k = 0; k < lp.size(); ++k) {
    const Pair& q = lp[k];
    if (!counted_here(p, q)) continue;
    pairs.insert(pairs.end(), {double(p.id[q.i]), double(p.id[q.j]), q.contact ? 1.0 : 0.0, q.springs.xi_t.x(),
                               q.springs.xi_t.y(), q.springs.xi_r.x(), q.springs.xi_r.y()});
    put_record(pairs, record_of[k] < 0 ? nullptr : &(*contacts)[record_of[k]]);
  }
  return pairs;
}

// The gathered particles in id order into out (particles, owners, fields); returns the
// displacements and fills index (id → position).
std::vector<Vec2> take_gathered_particles(const std::vector<double>& all, const std::vector<int>& counts,
                                          std::size_t fields, GatheredState& out,
                                          std::unordered_map<std::int64_t, int>& index) {
  const std::size_t words = kParticleWords + 2 + 3 * fields;
  const std::size_t n = all.size() / words;
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return all[a * words] < all[b * words]; });
  std::vector<int> source;
  for (std::size_t r = 0; r < counts.size(); ++r) source.insert(source.end(), counts[r] / words, static_cast<int>(r));
  Particles& gp = out.state.particles;
  gp.resize(static_cast<int>(n));
  std::vector<Vec2> moved(n);
  for (std::size_t k = 0; k < n; ++k) {
    const double* b = &all[order[k] * words];
    gp.id[k] = static_cast<std::int64_t>(b[0]);
    gp.pos[k] = Vec2(b[1], b[2]);
    gp.radius[k] = b[3];
    gp.psi[k] = b[4];
    gp.U[k] = Vec2(b[5], b[6]);
    gp.W[k] = b[7];
    moved[k] = Vec2(b[8], b[9]);
    for (std::size_t m = 0; m < fields; ++m)
      for (int c = 0; c < 3; ++c) out.fields[m].push_back(b[10 + 3 * m + c]);
    out.owner.push_back(source[order[k]]);
    index.emplace(gp.id[k], static_cast<int>(k));
  }
  return moved;
}

// The gathered pairs in the canonical order of the whole list (by (i, j)), with the contact
// records following their pairs into out.contacts.
std::vector<Pair> take_gathered_pairs(const std::vector<double>& all, const std::unordered_map<std::int64_t, int>& index,
                                      GatheredState& out) {
  const std::size_t words = kPairWords + kRecordWords;
  std::vector<Pair> pairs;
  for (std::size_t k = 0; k + words <= all.size(); k += words) {
    const double* b = &all[k];
    Pair q;
    q.i = index.at(static_cast<std::int64_t>(b[0]));
    q.j = index.at(static_cast<std::int64_t>(b[1]));
    q.contact = b[2] != 0;
    q.springs.xi_t = Vec2(b[3], b[4]);
    q.springs.xi_r = Vec2(b[5], b[6]);
    pairs.push_back(q);
  }
  std::vector<std::size_t> order(pairs.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return std::make_pair(pairs[a].i, pairs[a].j) < std::make_pair(pairs[b].i, pairs[b].j);
  });
  std::vector<Pair> sorted;
  for (std::size_t k : order) {
    sorted.push_back(pairs[k]);
    const double* b = &all[k * words + kPairWords];
    if (b[0] != 0) out.contacts.push_back(take_record(b, static_cast<int>(sorted.size() - 1)));
  }
  return sorted;
}

}  // namespace

void SpatialDomain::gather(const State& local, const std::vector<ContactRecord>* contacts, double rate,
                           const std::vector<const std::vector<double>*>& fields, GatheredState& out) const {
  StageScope stage(Stage::comm);
  std::vector<int> particle_counts;
  const std::vector<double> all_particles = gather_to_root(comm_, owned_words(local, fields), &particle_counts);
  const std::vector<double> all_pairs = gather_to_root(comm_, counted_pair_words(local, contacts));
  State& g = out.state;
  g.box = local.box;
  g.time = local.time;
  g.step = local.step;
  g.particles = Particles{};
  out.owner.clear();
  out.fields.assign(fields.size(), {});
  out.contacts.clear();
  out.rate = rate;
  if (rank_ != 0) return;
  std::unordered_map<std::int64_t, int> index;
  std::vector<Vec2> moved = take_gathered_particles(all_particles, particle_counts, fields.size(), out, index);
  std::vector<Pair> pairs = take_gathered_pairs(all_pairs, index, out);
  const bool has_moved = !local.pairs.moved().empty();
  g.pairs.restore(std::move(pairs), has_moved ? std::move(moved) : std::vector<Vec2>{}, local.pairs.strain_at_build(),
                  local.pairs.rebuilds(), local.pairs.a_max());
}

}  // namespace thicken
