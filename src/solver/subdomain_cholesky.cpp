#include "subdomain_cholesky.hpp"
#include "petsc_check.hpp"
#include "ordering.hpp"
#include <algorithm>
#include <cstring>
#include <limits>
#include <tuple>

namespace thicken {

namespace {

// -log_view events: the separator tree's factorisation and solves (waits included).
const FactorEvents& events() {
  static const FactorEvents e("SeparatorFactor", "SeparatorSolve");
  return e;
}

// The block pattern (CSR, upper triangle) of A's diagonal part, SeqSBAIJ, while this lives.
struct DiagonalPattern {
  Mat Ad = nullptr;
  PetscInt rows = 0;
  const PetscInt *ia = nullptr, *ja = nullptr;
  explicit DiagonalPattern(Mat A) {
    PetscBool done;
    THICKEN_PETSC_CALL(MatGetDiagonalBlock(A, &Ad));
    THICKEN_PETSC_CALL(MatGetRowIJ(Ad, 0, PETSC_FALSE, PETSC_TRUE, &rows, &ia, &ja, &done));
    if (!done) throw SolveError("subdomain Cholesky: MatGetRowIJ gave no block pattern");
  }
  ~DiagonalPattern() {
    PetscBool done;
    MatRestoreRowIJ(Ad, 0, PETSC_FALSE, PETSC_TRUE, &rows, &ia, &ja, &done);
  }
  DiagonalPattern(const DiagonalPattern&) = delete;
  DiagonalPattern& operator=(const DiagonalPattern&) = delete;
};

// offsets[q] = Σ_{p<q} counts[p], for q = 0 … counts.size().
void offsets_of(const std::vector<int>& counts, std::vector<int>& offsets) {
  offsets.assign(counts.size() + 1, 0);
  for (std::size_t q = 0; q < counts.size(); ++q) offsets[q + 1] = offsets[q] + counts[q];
}

}  // namespace

SubdomainCholesky::SubdomainCholesky(MPI_Comm comm) : comm_(comm), tree_(comm) {
  MPI_Comm_rank(comm_, &rank_);
  MPI_Comm_size(comm_, &size_);
  // -log_view matches events across ranks by their order of registration: register them on
  // every rank now, not at first use.
  events();
}

std::string SubdomainCholesky::agree(const std::string& local) {
  int first = local.empty() ? size_ : rank_;
  MPI_Allreduce(MPI_IN_PLACE, &first, 1, MPI_INT, MPI_MIN, comm_);
  if (first == size_) return "";
  std::string text = local;
  int length = static_cast<int>(text.size());
  MPI_Bcast(&length, 1, MPI_INT, first, comm_);
  text.resize(length);
  MPI_Bcast(text.data(), length, MPI_CHAR, first, comm_);
  return text;
}

// One function on purpose: its phases (this rank's blocks in higher ranks' columns, the
// separator on every rank, the local order, the local pattern with the sources of its
// blocks, the separator tree over every rank's separator blocks) are collective in this order and
// each reads the arrays of the ones before.
void SubdomainCholesky::analyse(Mat A) {
  analysed_ = false;
  PetscInt first, last;
  THICKEN_PETSC_CALL(MatGetOwnershipRange(A, &first, &last));
  first /= 3, last /= 3;  // block rows
  const DiagonalPattern diagonal(A);
  const PetscInt* ia = diagonal.ia;
  const PetscInt* ja = diagonal.ja;
  owned_ = static_cast<int>(diagonal.rows);
  // The blocks of this rank's rows in higher ranks' columns (SBAIJ stores the upper triangle,
  // so a rank's rows reach higher ranks only); every such column is a separator particle.
  coupled_rows_.clear();
  coupled_start_.assign(1, 0);
  std::vector<int> ghost_columns;  // global block columns, per coupled row in order
  THICKEN_PETSC_CALL(MatGetRowUpperTriangular(A));
  for (int r = 0; r < owned_; ++r) {
    PetscInt nc;
    const PetscInt* cols;
    THICKEN_PETSC_CALL(MatGetRow(A, 3 * (first + r), &nc, &cols, nullptr));
    const std::size_t before = ghost_columns.size();
    for (PetscInt e = 0; e < nc; ++e)
      if (cols[e] >= 3 * last && cols[e] % 3 == 0) ghost_columns.push_back(static_cast<int>(cols[e] / 3));
    THICKEN_PETSC_CALL(MatRestoreRow(A, 3 * (first + r), &nc, &cols, nullptr));
    if (ghost_columns.size() > before) {
      coupled_rows_.push_back(r);
      coupled_start_.push_back(static_cast<int>(ghost_columns.size()));
    }
  }
  THICKEN_PETSC_CALL(MatRestoreRowUpperTriangular(A));
  // The separator on every rank: the union of all ranks' higher-rank columns, ascending.
  std::vector<int> mine = ghost_columns;
  std::sort(mine.begin(), mine.end());
  mine.erase(std::unique(mine.begin(), mine.end()), mine.end());
  int count = static_cast<int>(mine.size());
  std::vector<int> counts(size_);
  MPI_Allgather(&count, 1, MPI_INT, counts.data(), 1, MPI_INT, comm_);
  std::vector<int> offsets;
  offsets_of(counts, offsets);
  std::vector<int> separator(offsets.back());
  MPI_Allgatherv(mine.data(), count, MPI_INT, separator.data(), counts.data(), offsets.data(), MPI_INT, comm_);
  std::sort(separator.begin(), separator.end());
  separator.erase(std::unique(separator.begin(), separator.end()), separator.end());
  separator_ = static_cast<int>(separator.size());
  auto separator_index = [&](int global) {
    return static_cast<int>(std::lower_bound(separator.begin(), separator.end(), global) - separator.begin());
  };
  // Local order: the interior by nested dissection of its pairs, then this rank's separator
  // particles and those of higher ranks it couples to.
  std::vector<int> interior_index(owned_, -1);
  std::vector<int> owned_separator;
  interior_ = 0;
  for (int r = 0; r < owned_; ++r) {
    if (std::binary_search(separator.begin(), separator.end(), static_cast<int>(first + r))) owned_separator.push_back(r);
    else interior_index[r] = interior_++;
  }
  std::vector<PairIndex> interior_pairs;
  for (int r = 0; r < owned_; ++r)
    for (PetscInt s = ia[r]; s < ia[r + 1]; ++s)
      if (ja[s] != r && interior_index[r] >= 0 && interior_index[ja[s]] >= 0)
        interior_pairs.emplace_back(interior_index[r], interior_index[ja[s]]);
  const std::vector<int> order = nested_dissection(interior_, interior_pairs);
  const int boundary = static_cast<int>(owned_separator.size() + mine.size());
  position_.assign(owned_, -1);
  for (int r = 0; r < owned_; ++r)
    if (interior_index[r] >= 0) position_[r] = order[interior_index[r]];
  // The separator blocks (this rank's, then the ghosts in `mine`), ordered by the first
  // interior position among their neighbours: blocks next to the same part of the dissection
  // tree have nearly the same rows of L, which the block Cholesky eliminates together.
  std::vector<int> first_neighbour(boundary, interior_);
  auto boundary_of = [&](int r) {  // owned block r's index among the separator blocks, or −1
    const auto at = std::lower_bound(owned_separator.begin(), owned_separator.end(), r);
    return at != owned_separator.end() && *at == r ? static_cast<int>(at - owned_separator.begin()) : -1;
  };
  auto ghost_of = [&](int g) {
    return static_cast<int>(owned_separator.size() + (std::lower_bound(mine.begin(), mine.end(), g) - mine.begin()));
  };
  auto touch = [&](int b, int interior_block) {
    if (b >= 0 && interior_block >= 0) first_neighbour[b] = std::min(first_neighbour[b], position_[interior_block]);
  };
  for (int r = 0; r < owned_; ++r)
    for (PetscInt s = ia[r]; s < ia[r + 1]; ++s) {
      const int c = static_cast<int>(ja[s]);
      touch(boundary_of(r), interior_index[c] >= 0 ? c : -1);
      touch(boundary_of(c), interior_index[r] >= 0 ? r : -1);
    }
  for (std::size_t k = 0; k + 1 < coupled_start_.size(); ++k)
    for (int t = coupled_start_[k]; t < coupled_start_[k + 1]; ++t)
      touch(ghost_of(ghost_columns[t]), interior_index[coupled_rows_[k]] >= 0 ? coupled_rows_[k] : -1);
  std::vector<int> by_neighbour(boundary);
  for (int b = 0; b < boundary; ++b) by_neighbour[b] = b;
  std::stable_sort(by_neighbour.begin(), by_neighbour.end(),
                   [&](int a, int b) { return first_neighbour[a] < first_neighbour[b]; });
  std::vector<int> boundary_position(boundary);
  boundary_.assign(boundary, 0);
  const int owned_count = static_cast<int>(owned_separator.size());
  for (int rank = 0; rank < boundary; ++rank) {
    const int b = by_neighbour[rank];
    boundary_position[b] = interior_ + rank;
    boundary_[rank] = separator_index(b < owned_count ? static_cast<int>(first + owned_separator[b]) : mine[b - owned_count]);
  }
  for (int b = 0; b < owned_count; ++b) position_[owned_separator[b]] = boundary_position[b];
  auto ghost_position = [&](int g) { return boundary_position[ghost_of(g)]; };
  // The local matrix's upper triangle: (row, column, source), source s ≥ 0 the diagonal
  // part's slot s, −1 − s its transpose, kCoupled + k the k-th coupled block (kTransposed
  // added for its transpose), kZero none.
  constexpr long kCoupled = 1L << 40, kTransposed = 1L << 39, kZero = 1L << 41;
  std::vector<std::tuple<int, int, long>> entries;
  for (int r = 0; r < owned_; ++r)
    for (PetscInt s = ia[r]; s < ia[r + 1]; ++s) {
      const int pr = position_[r], pc = position_[ja[s]];
      entries.emplace_back(std::min(pr, pc), std::max(pr, pc), pr <= pc ? s : -1 - s);
    }
  const PetscInt diagonal_blocks = ia[owned_];
  for (std::size_t k = 0; k + 1 < coupled_start_.size(); ++k)
    for (int t = coupled_start_[k]; t < coupled_start_[k + 1]; ++t) {
      const int pr = position_[coupled_rows_[k]], pc = ghost_position(ghost_columns[t]);
      entries.emplace_back(std::min(pr, pc), std::max(pr, pc), kCoupled + t + (pr <= pc ? 0 : kTransposed));
    }
  for (int g : mine) entries.emplace_back(ghost_position(g), ghost_position(g), kZero);  // the owner adds A_gg
  std::sort(entries.begin(), entries.end());
  const int n = interior_ + boundary;
  std::vector<PetscInt> local_ia(n + 1, 0), local_ja(entries.size());
  diagonal_source_.assign(diagonal_blocks, 0);
  coupled_slots_.assign(ghost_columns.size(), 0);
  for (std::size_t e = 0; e < entries.size(); ++e) {
    const auto [row, column, source] = entries[e];
    if (e > 0 && std::get<0>(entries[e - 1]) == row && std::get<1>(entries[e - 1]) == column)
      throw SolveError("subdomain Cholesky: a block stored twice");
    ++local_ia[row + 1];
    local_ja[e] = column;
    const int slot = static_cast<int>(e);
    if (source >= kZero) continue;
    if (source >= kCoupled + kTransposed) coupled_slots_[source - kCoupled - kTransposed] = -1 - slot;
    else if (source >= kCoupled) coupled_slots_[source - kCoupled] = slot;
    else if (source >= 0) diagonal_source_[source] = slot;
    else diagonal_source_[-1 - source] = -1 - slot;
  }
  for (int r = 0; r < n; ++r) local_ia[r + 1] += local_ia[r];
  local_.analyse(n, local_ia.data(), local_ja.data(), interior_);
  factor_work_per_block_ = local_.factor_work_per_block();
  MPI_Allreduce(MPI_IN_PLACE, &factor_work_per_block_, 1, MPI_DOUBLE, MPI_MAX, comm_);
  values_.assign(9 * entries.size(), 0.0);
  tree_.analyse(boundary_, separator_);
  analysed_ = true;
}

// One function on purpose: the values into the analysed local pattern, the interior's
// factorisation, and the Schur complement's elimination by the separator tree are collective
// steps in this order over the same buffers.
std::string SubdomainCholesky::factorise(Mat A) {
  PetscInt first, last;
  THICKEN_PETSC_CALL(MatGetOwnershipRange(A, &first, &last));
  // A pattern other than the analysed one (the caller did not forget_pattern) is an error on
  // every rank, found before any rank factorises.
  Mat Ad;
  int changed;
  {
    const DiagonalPattern diagonal(A);
    Ad = diagonal.Ad;
    changed = diagonal.rows != owned_ || static_cast<std::size_t>(diagonal.ia[diagonal.rows]) != diagonal_source_.size();
  }
  PetscScalar* v;
  THICKEN_PETSC_CALL(MatSeqSBAIJGetArray(Ad, &v));
  for (std::size_t s = 0; !changed && s < diagonal_source_.size(); ++s) {
    const int to = diagonal_source_[s];
    const double* from = v + 9 * s;
    double* w = values_.data() + 9 * static_cast<std::size_t>(to >= 0 ? to : -1 - to);
    if (to >= 0) std::memcpy(w, from, 9 * sizeof(double));
    else
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) w[a + 3 * b] = from[b + 3 * a];  // blocks column by column
  }
  THICKEN_PETSC_CALL(MatSeqSBAIJRestoreArray(Ad, &v));
  THICKEN_PETSC_CALL(MatGetRowUpperTriangular(A));
  for (std::size_t k = 0; !changed && k < coupled_rows_.size(); ++k)
    for (int a = 0; a < 3; ++a) {
      const PetscInt row = 3 * (first / 3 + coupled_rows_[k]) + a;
      PetscInt nc;
      const PetscInt* cols;
      const PetscScalar* vals;
      THICKEN_PETSC_CALL(MatGetRow(A, row, &nc, &cols, &vals));
      int e_off = 0;
      const int blocks = coupled_start_[k + 1] - coupled_start_[k];
      for (PetscInt e = 0; e < nc; ++e) {
        if (cols[e] < last) continue;
        if (e_off >= 3 * blocks) {
          e_off = -1;  // more blocks than analysed
          break;
        }
        const int slot = coupled_slots_[coupled_start_[k] + e_off / 3], c = static_cast<int>(cols[e] % 3);
        if (slot >= 0) values_[9 * static_cast<std::size_t>(slot) + a + 3 * c] = vals[e];
        else values_[9 * static_cast<std::size_t>(-1 - slot) + c + 3 * a] = vals[e];  // the transpose
        ++e_off;
      }
      THICKEN_PETSC_CALL(MatRestoreRow(A, row, &nc, &cols, &vals));
      if (e_off != 3 * blocks) changed = 1;
    }
  THICKEN_PETSC_CALL(MatRestoreRowUpperTriangular(A));
  MPI_Allreduce(MPI_IN_PLACE, &changed, 1, MPI_INT, MPI_MAX, comm_);
  if (changed) throw SolveError("subdomain Cholesky: the matrix's pattern changed without forget_pattern");
  const int failed = local_.factorise(values_.data());
  std::string why = agree(failed < 0 ? "" : "on rank " + std::to_string(rank_) + " (interior), " + local_.failure());
  if (!why.empty()) return why;
  // Ŝ = Σ over ranks of their parts, eliminated by the separator tree.
  PetscLogEventBegin(events().factor, 0, 0, 0, 0);
  const std::string front_failure = tree_.factorise(local_.separator_schur().data());
  PetscLogEventEnd(events().factor, 0, 0, 0, 0);
  return agree(front_failure);
}

std::string SubdomainCholesky::factor(Mat A) {
  PetscInt bs;
  THICKEN_PETSC_CALL(MatGetBlockSize(A, &bs));
  PetscBool sbaij = PETSC_FALSE;
  THICKEN_PETSC_CALL(PetscObjectTypeCompareAny((PetscObject)A, &sbaij, MATMPISBAIJ, MATSEQSBAIJ, ""));
  if (!sbaij || bs != 3) throw SolveError("subdomain Cholesky: the matrix must be SBAIJ with 3×3 blocks");
  if (!analysed_) analyse(A);
  failure_ = factorise(A);
  return failure_;
}

void SubdomainCholesky::solve(const double* const* b, double* const* x, int columns) {
  if (!analysed_) throw SolveError("subdomain Cholesky: solve before factor");
  if (columns < 1 || columns > 4) throw SolveError("subdomain Cholesky: at most 4 right-hand sides at once");
  const int M = columns == 1 ? 1 : columns == 2 ? 2 : 4;  // three are solved as four
  work_.assign(3 * static_cast<std::size_t>(local_.blocks()) * M, 0.0);
  double* w = work_.data();
  for (int r = 0; r < owned_; ++r)
    for (int a = 0; a < 3; ++a)
      for (int c = 0; c < columns; ++c) w[M * (3 * position_[r] + a) + c] = b[c][3 * r + a];
  solve_work(M, BlockCholesky::Precision::full);
  for (int r = 0; r < owned_; ++r)
    for (int a = 0; a < 3; ++a)
      for (int c = 0; c < columns; ++c) x[c][3 * r + a] = w[M * (3 * position_[r] + a) + c];
}

void SubdomainCholesky::solve_interleaved(const double* b, double* x, BlockCholesky::Precision p) {
  if (!analysed_) throw SolveError("subdomain Cholesky: solve before factor");
  work_.assign(6 * static_cast<std::size_t>(local_.blocks()), 0.0);
  double* w = work_.data();
  for (int r = 0; r < owned_; ++r) std::memcpy(w + 6 * position_[r], b + 6 * r, 6 * sizeof(double));
  solve_work(2, p);
  for (int r = 0; r < owned_; ++r) std::memcpy(x + 6 * r, w + 6 * position_[r], 6 * sizeof(double));
}

void SubdomainCholesky::solve_one_of_two(const double* b, double* x, int column, BlockCholesky::Precision p) {
  if (!analysed_) throw SolveError("subdomain Cholesky: solve before factor");
  if (column != 0 && column != 1) throw SolveError("subdomain Cholesky: column 0 or 1 of two");
  work_.assign(3 * static_cast<std::size_t>(local_.blocks()), 0.0);
  double* w = work_.data();
  for (int r = 0; r < owned_; ++r)
    for (int a = 0; a < 3; ++a) w[3 * position_[r] + a] = b[2 * (3 * r + a) + column];
  solve_work(1, p);
  for (int r = 0; r < owned_; ++r)
    for (int a = 0; a < 3; ++a) x[2 * (3 * r + a) + column] = w[3 * position_[r] + a];
}

void SubdomainCholesky::solve_work(int M, BlockCholesky::Precision p) {
  double* w = work_.data();
  if (!failure_.empty()) {  // no factor to solve with (every rank knows): NaN, as KSP is told
    std::fill(work_.begin(), work_.end(), std::numeric_limits<double>::quiet_NaN());
    return;
  }
  local_.forward(w, M, p);
  // The separator's right-hand side b_S − Σ_p L_{S I_p} y_{I_p}, summed and solved up and down
  // the separator tree; x_S comes back in place (its M columns interleaved as the sweeps').
  PetscLogEventBegin(events().solve, 0, 0, 0, 0);
  tree_.solve(w + 3 * static_cast<std::size_t>(M) * interior_, M, p == BlockCholesky::Precision::single);
  PetscLogEventEnd(events().solve, 0, 0, 0, 0);
  local_.backward(w, M, p);
}

}  // namespace thicken
