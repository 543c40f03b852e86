#include "block_cholesky.hpp"
#include "petsc_check.hpp"
#include <petscblaslapack.h>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <type_traits>

namespace thicken {

namespace {

// -log_view events: the numeric factorisation, and the triangular solves (one event per pass
// over L, whatever the number of columns).
const FactorEvents& events() {
  static const FactorEvents e("BlockCholFactor", "BlockCholSolve");
  return e;
}

// Independent rows eliminated together (eliminate_independent_rows): wider groups than this
// were not faster (docs/performance.md, "Measurements behind the code").
constexpr int kLanes = 8;
// A supernode's rows are reduced by the other columns one at a time: these rows share few of
// those columns, so reducing several together gains nothing.
constexpr int kCoupled = 1;

// m = L⁻¹ (row-major) of the lower triangular pivot block L = [l00; l10 l11; l20 l21 l22].
void store_inverse(double* m, double l00, double l10, double l20, double l11, double l21, double l22) {
  m[0] = 1 / l00, m[4] = 1 / l11, m[8] = 1 / l22;
  m[1] = m[2] = m[5] = 0;
  m[3] = -l10 * m[0] * m[4];
  m[7] = -l21 * m[4] * m[8];
  m[6] = -(m[7] * l10 + m[8] * l20) * m[0];
}

std::string pivot_failure(int k, int n) {
  return "the pivot block of block row " + std::to_string(k) + " of " + std::to_string(n) +
         " is not positive definite (a NaN or a negative drag)";
}

}  // namespace

BlockCholesky::BlockCholesky() { events(); }

// One function on purpose: from the pattern to the elimination plan (the upper triangle by
// columns, the elimination tree, the column counts of L, the supernodes and the separator's
// rows) is one chain in which each phase reads the arrays of the one before.
void BlockCholesky::analyse(int n, const PetscInt* ia, const PetscInt* ja, int interior) {
  n_ = -1;
  const int m = interior < 0 || interior > n ? n : interior;
  // The upper triangle by columns (rows ascending within each).
  upper_start_.assign(n + 1, 0);
  diagonal_slot_.assign(n, -1);
  for (int r = 0; r < n; ++r)
    for (PetscInt s = ia[r]; s < ia[r + 1]; ++s) {
      const PetscInt c = ja[s];
      if (c < r || c >= n) throw SolveError("block Cholesky: a block outside the upper triangle");
      if (c == r) diagonal_slot_[r] = static_cast<int>(s);
      else ++upper_start_[c + 1];
    }
  for (int k = 0; k < n; ++k) {
    if (diagonal_slot_[k] < 0) throw SolveError("block Cholesky: a diagonal block is missing");
    upper_start_[k + 1] += upper_start_[k];
  }
  upper_rows_.resize(upper_start_[n]);
  upper_slots_.resize(upper_start_[n]);
  std::vector<int> next(upper_start_.begin(), upper_start_.end() - 1);
  for (int r = 0; r < n; ++r)
    for (PetscInt s = ia[r]; s < ia[r + 1]; ++s)
      if (ja[s] != r) {
        const int at = next[ja[s]]++;
        upper_rows_[at] = r;
        upper_slots_[at] = static_cast<int>(s);
      }
  // Elimination tree (Liu's algorithm with path compression, Davis §4.1).
  std::vector<int> parent(n, -1), ancestor(n, -1);
  for (int k = 0; k < n; ++k)
    for (int t = upper_start_[k]; t < upper_start_[k + 1]; ++t)
      for (int i = upper_rows_[t]; i != -1 && i < k;) {
        const int up = ancestor[i];
        ancestor[i] = k;
        if (up == -1) parent[i] = k;
        i = up;
      }
  // Row k of L is the set of tree nodes reached from the rows of A's column k (Davis §4.2),
  // taken in ascending order, which is a topological order of the row's dependencies. Of a
  // separator row only the interior columns (below m) are computed: L_SI = A_SI L_IIᵀ⁻¹ is the
  // solve with L_II alone, so its pattern is the reach within the interior's tree.
  std::vector<int> mark(n, -1), row_column;
  row_start_.assign(n + 1, 0);
  for (int k = 0; k < n; ++k) {
    mark[k] = k;
    const std::size_t begin = row_column.size();
    for (int t = upper_start_[k]; t < upper_start_[k + 1]; ++t)
      for (int i = upper_rows_[t]; i < m && mark[i] != k; i = parent[i]) {
        row_column.push_back(i);
        mark[i] = k;
      }
    std::sort(row_column.begin() + begin, row_column.end());
    row_start_[k + 1] = static_cast<int>(row_column.size());
  }
  // Column storage of L; the rows of a column are ascending because rows are filled in order.
  column_start_.assign(n + 1, 0);
  for (int i : row_column) ++column_start_[i + 1];
  for (int i = 0; i < n; ++i) column_start_[i + 1] += column_start_[i];
  row_.resize(row_column.size());
  row_position_.resize(row_column.size());
  next.assign(column_start_.begin(), column_start_.end() - 1);
  for (int k = 0; k < n; ++k)
    for (int t = row_start_[k]; t < row_start_[k + 1]; ++t) {
      const int q = next[row_column[t]]++;
      row_[q] = k;
      row_position_[t] = q;
    }
  column_of_ = std::move(row_column);
  double blocks = 0, work = 0;
  for (int j = 0; j < m; ++j) {
    const double c = column_start_[j + 1] - column_start_[j] + 1;
    blocks += c, work += c * c;
  }
  factor_work_per_block_ = m > 0 ? work / blocks : 0;
  find_supernodes(parent, m);
  separator_rows_.resize(n - m);
  std::iota(separator_rows_.begin(), separator_rows_.end(), m);
  lower_.assign(9 * row_.size(), 0.0);
  single_ = single_from_ >= 0 && static_cast<long>(row_.size()) >= single_from_;
  lower_single_.assign(single_ ? 9 * row_.size() : 0, 0.0f);
  diagonal_inverse_.assign(9 * static_cast<std::size_t>(n), 0.0);
  work_.assign(12 * static_cast<std::size_t>(n), 0.0);
  const std::size_t separator = 3 * static_cast<std::size_t>(n - m);
  schur_.assign(separator * separator, 0.0);
  const int lanes = !supernodes_.empty() ? kCoupled : separator > 0 ? kLanes : 0;
  lanes_.assign(12 * static_cast<std::size_t>(lanes) * n, 0.0);
  m_ = m;
  n_ = n;
}

// Supernodes, for a factorisation large enough that dense kernels pay (its top has
// supernodal_root_ rows: the longest chain in the interior's elimination tree, the nested
// dissection's top separator, or a separator, which is the dense top of a rank's part across
// ranks): the chains with at least supernode_chain_ rows, and all the interior rows
// above them (closed towards the root), cut into fundamental supernodes, whose columns have the
// same rows below the supernode (struct(L_*j) = {j + 1} ∪ struct(L_*,j+1), Davis §4.1): their
// panels hold exactly the blocks of L, with no zeros.
void BlockCholesky::find_supernodes(const std::vector<int>& parent, int m) {
  const int threshold = supernode_chain_;
  const int n = static_cast<int>(parent.size());
  supernodes_.clear();
  panel_rows_.clear();
  coupled_rows_.clear();
  supernode_of_.assign(m, -1);
  auto linked = [&](int j) { return parent[j] == j + 1 && j + 1 < m; };
  std::vector<char> in_panels(m, 0);
  int longest = 0;
  for (int j = 0; j < m;) {
    int end = j + 1;
    while (end < m && linked(end - 1)) ++end;
    longest = std::max(longest, end - j);
    if (threshold > 0 && end - j >= threshold) std::fill(in_panels.begin() + j, in_panels.begin() + end, 1);
    j = end;
  }
  if (threshold <= 0 || supernodal_root_ <= 0 || std::max(longest, n - m) < supernodal_root_) return;
  for (int j = 0; j < m; ++j)
    if (in_panels[j] && parent[j] >= 0 && parent[j] < m) in_panels[parent[j]] = 1;
  auto rows_below = [&](int j) { return column_start_[j + 1] - column_start_[j]; };  // of column j of L
  std::size_t panel = 0, largest_update = 0;
  for (int first = 0; first < m;) {
    if (!in_panels[first]) {
      ++first;
      continue;
    }
    Supernode s;
    s.first = first;
    s.end = first + 1;
    for (int below = rows_below(first); s.end < m && in_panels[s.end] && linked(s.end - 1); ++s.end) {
      const int next = rows_below(s.end);
      if (next != below - 1) break;
      below = next;
    }
    s.below.assign(row_.begin() + column_start_[s.end - 1], row_.begin() + column_start_[s.end]);  // separator rows last
    s.panel = panel;
    panel += static_cast<std::size_t>(s.rows()) * s.columns();
    for (int r = s.first; r < s.end; ++r) {
      supernode_of_[r] = static_cast<int>(supernodes_.size());
      panel_rows_.push_back(r);
    }
    const std::size_t below = s.below.size();
    largest_update = std::max(largest_update, 9 * below * below);
    first = s.end;
    supernodes_.push_back(std::move(s));
  }
  panels_.assign(panel, 0.0);  // each factorisation writes them whole (fundamental supernodes)
  update_.assign(largest_update, 0.0);
  relative_.resize(3 * static_cast<std::size_t>(n));
  coupled_rows_ = panel_rows_;  // and a separator's rows, which need the interior's columns only
  for (int k = m; k < n; ++k) coupled_rows_.push_back(k);
}

int BlockCholesky::Supernode::position(int r) const {
  if (r < end) return r - first;
  return end - first + static_cast<int>(std::lower_bound(below.begin(), below.end(), r) - below.begin());
}

int BlockCholesky::factorise(const double* values) {
  if (n_ < 0) throw SolveError("block Cholesky: factorise before analyse");
  PetscLogEventBegin(events().factor, 0, 0, 0, 0);
  const int failed = factorise_rows(values);
  PetscLogEventEnd(events().factor, 0, 0, 0, 0);
  return failed;
}

int BlockCholesky::factorise_rows(const double* values) {
  // 3×3 blocks as three rows of a 4-wide vector (the fourth lane zero), so that a block's
  // update is nine vector multiply-adds (GCC/Clang vector extensions).
  typedef double V __attribute__((vector_size(32)));
  auto load = [](const double* p) {
    V v;
    std::memcpy(&v, p, sizeof v);
    return v;
  };
  auto store = [](double* p, const V& v) { std::memcpy(p, &v, sizeof v); };
  failure_.clear();
  // X_r = A_rk − Σ_{m<r} L_rm L_kmᵀ = L_rr L_krᵀ for r in row k, row a of block r at 12 r + 4 a.
  double* X = work_.data();
  for (int k = 0; k < m_; ++k) {
    if (supernode_of_[k] >= 0) continue;  // a supernode's row: factorise_supernodes
    for (int t = upper_start_[k]; t < upper_start_[k + 1]; ++t) {
      const double* a = values + 9 * static_cast<std::size_t>(upper_slots_[t]);  // column-major A_rk
      double* x = X + 12 * upper_rows_[t];
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) x[4 * r + c] = a[r + 3 * c];
    }
    const double* akk = values + 9 * static_cast<std::size_t>(diagonal_slot_[k]);
    V D[3];  // rows of A_kk − Σ_i L_ki L_kiᵀ
    for (int r = 0; r < 3; ++r) D[r] = V{akk[r], akk[r + 3], akk[r + 6], 0};
    for (int t = row_start_[k]; t < row_start_[k + 1]; ++t) {
      const int i = column_of_[t], p = row_position_[t];
      double* xi = X + 12 * i;
      const double* m = diagonal_inverse_.data() + 9 * i;
      // Rows of L_kiᵀ = L_ii⁻¹ X_i (L_ii⁻¹ lower triangular).
      const V x0 = load(xi), x1 = load(xi + 4), x2 = load(xi + 8);
      const V w0 = m[0] * x0, w1 = m[3] * x0 + m[4] * x1, w2 = m[6] * x0 + m[7] * x1 + m[8] * x2;
      double* lki = lower_.data() + 9 * static_cast<std::size_t>(p);
      for (int r = 0; r < 3; ++r) {
        lki[3 * r] = w0[r], lki[3 * r + 1] = w1[r], lki[3 * r + 2] = w2[r];
        D[r] -= w0[r] * w0 + w1[r] * w1 + w2[r] * w2;
      }
      keep_single(p, lki);
      // The rows r (i < r < k) of column i computed so far: X_r −= L_ri L_kiᵀ.
      for (int q = column_start_[i]; q < p; ++q) {
        const double* l = lower_.data() + 9 * static_cast<std::size_t>(q);
        double* xr = X + 12 * row_[q];
        store(xr, load(xr) - (l[0] * w0 + l[1] * w1 + l[2] * w2));
        store(xr + 4, load(xr + 4) - (l[3] * w0 + l[4] * w1 + l[5] * w2));
        store(xr + 8, load(xr + 8) - (l[6] * w0 + l[7] * w1 + l[8] * w2));
      }
      std::fill(xi, xi + 12, 0.0);
    }
    // L_kk = chol(D), stored as its inverse.
    const double l00 = std::sqrt(D[0][0]);
    const double l10 = D[1][0] / l00, l20 = D[2][0] / l00;
    const double l11 = std::sqrt(D[1][1] - l10 * l10);
    const double l21 = (D[2][1] - l20 * l10) / l11;
    const double l22 = std::sqrt(D[2][2] - l20 * l20 - l21 * l21);
    if (!(l00 > 0 && l11 > 0 && l22 > 0) || !std::isfinite(l00 * l11 * l22)) {
      std::fill(work_.begin(), work_.end(), 0.0);  // ready for the next factorisation
      failure_ = pivot_failure(k, n_);
      return k;
    }
    store_inverse(diagonal_inverse_.data() + 9 * k, l00, l10, l20, l11, l21, l22);
  }
  if (!supernodes_.empty()) return factorise_supernodes(values);
  if (m_ < n_) factorise_separator_rows(values);
  return -1;
}

// One function on purpose: its numbered stages share the lane buffers and the panels that
// the inner loops fill, and the whole is the hot kernel of a factorisation.
int BlockCholesky::factorise_supernodes(const double* values) {
  // 1. The supernodes' rows and a separator's in their columns eliminated by blocks, and their
  //    Schur complement A_BB − L_BS L_BSᵀ (B these rows, S the others) into the panels, block
  //    (k, r) of row k for its columns r in supernodes and r = k, and into the separator's
  //    Schur complement, blocks (r, k) of its rows r ≤ k.
  constexpr int kWidth = 4 * kCoupled, kBlock = 3 * kWidth;
  auto by_blocks = [this](int i) { return supernode_of_[i] < 0; };
  auto into_panels = [this](int lane, int k, const double* X) {
    const Supernode* s = nullptr;
    int position = 0;
    auto put = [&](int r) {
      if (s != &supernodes_[supernode_of_[r]]) {
        s = &supernodes_[supernode_of_[r]];
        position = s->position(k);
      }
      const std::size_t w = s->columns();
      double* u = panels_.data() + s->panel + w * 3 * position + 3 * (r - s->first);  // L(3 pos + a, 3 (r − first) + c)
      const double* xr = X + static_cast<std::size_t>(kBlock) * r;                   // X_r(c, a) = block (r, k)
      for (int a = 0; a < 3; ++a)
        for (int c = 0; c < 3; ++c) u[c + w * a] = xr[kWidth * c + 4 * lane + a];
    };
    for (int t = row_start_[k]; t < row_start_[k + 1]; ++t)
      if (supernode_of_[column_of_[t]] >= 0) put(column_of_[t]);
    if (k < m_) put(k);
    else store_schur_column<kCoupled>(lane, k, X);
  };
  // The rows written: those of the columns used, up to the last row, and the rows' own blocks of A.
  auto clear = [this](const int* rows, int lanes, int last, const std::vector<int>& columns, double* X) {
    auto zero = [X](int r) { std::fill_n(X + static_cast<std::size_t>(kBlock) * r, kBlock, 0.0); };
    for (int i : columns)
      for (int q = column_start_[i]; q < column_start_[i + 1] && row_[q] <= last; ++q) zero(row_[q]);
    for (int j = 0; j < lanes; ++j) {
      for (int t = upper_start_[rows[j]]; t < upper_start_[rows[j] + 1]; ++t) zero(upper_rows_[t]);
      zero(rows[j]);
    }
  };
  eliminate_independent_rows<kCoupled>(values, coupled_rows_, by_blocks, into_panels, clear);
  // 2. Each supernode J in turn, its panel F = [F_JJ; F_PJ] stored by rows (so the column-major
  //    U = Fᵀ for LAPACK): F_JJ = L_JJ L_JJᵀ and L_PJ = F_PJ L_JJ⁻ᵀ (DenseCholesky's blocked
  //    factorisation and triangular solve, dense_cholesky.hpp), and the update
  //    L_PJ L_PJᵀ subtracted from the panels of the supernodes above, one supernode A at a time:
  //    A's columns Q = P ∩ A are contiguous in P, and the rows R, the rest of P from Q on, are
  //    all among A's rows. Of the update only the lower triangle is formed (syrk for Q × Q,
  //    gemm for the rows below).
  for (Supernode& s : supernodes_) {
    double* U = panels_.data() + s.panel;
    const PetscBLASInt w = s.columns(), below = s.rows() - w;
    const int info = dense_.factorise(w, U, w);
    if (info != 0) {  // every entry of a panel is rewritten by the next factorisation (step 1)
      const int k = s.first + (info - 1) / 3;
      failure_ = pivot_failure(k, n_);
      return k;
    }
    if (below == 0) continue;
    const double one = 1, zero = 0;
    double* UP = U + static_cast<std::size_t>(w) * w;  // L_PJᵀ, column t for row t of P
    dense_.solve_transposed(w, below, U, w, UP, w);
    const int rows = static_cast<int>(s.below.size());
    for (int i = 0; i < rows;) {
      if (s.below[i] >= m_) {  // the separator's rows, the last: Ŝ −= L_SJ L_SJᵀ, its upper triangle
        const PetscBLASInt q = 3 * (rows - i);
        const double* Ui = UP + static_cast<std::size_t>(w) * 3 * i;
        BLASsyrk_("U", "T", &q, &w, &one, Ui, &w, &zero, update_.data(), &q);
        const std::size_t ld = 3 * static_cast<std::size_t>(n_ - m_);
        for (int t = i; t < rows; ++t)  // Ŝ's unknown of the update's x = 3 (t − i) + a
          for (int a = 0; a < 3; ++a) relative_[3 * (t - i) + a] = 3 * (s.below[t] - m_) + a;
        for (int y = 0; y < q; ++y) {
          double* column = schur_.data() + ld * relative_[y];
          const double* u = update_.data() + static_cast<std::size_t>(q) * y;
          for (int x = 0; x <= y; ++x) column[relative_[x]] -= u[x];
        }
        break;
      }
      const Supernode& a = supernodes_[supernode_of_[s.below[i]]];
      int end = i;
      while (end < rows && s.below[end] < a.end) ++end;
      // W(x, y) = (L_R L_Qᵀ)(y, x) for x in Q, y in R, column-major with leading dimension q.
      const PetscBLASInt q = 3 * (end - i), rest = 3 * (rows - end);
      const double* Ui = UP + static_cast<std::size_t>(w) * 3 * i;
      double* W = update_.data();
      BLASsyrk_("U", "T", &q, &w, &one, Ui, &w, &zero, W, &q);
      if (rest > 0) BLASgemm_("T", "N", &q, &rest, &w, &one, Ui, &w, Ui + static_cast<std::size_t>(w) * q, &w, &zero, W + q * q, &q);
      for (int t = i, p = 0; t < rows; ++t) relative_[t] = a.position(s.below[t], p);  // rows of a's panel
      const bool contiguous = s.below[end - 1] - s.below[i] == end - 1 - i;  // Q adjacent columns of A
      const std::size_t wa = a.columns();
      for (int t = i; t < rows; ++t)
        for (int e = 0; e < 3; ++e) {
          double* ua = panels_.data() + a.panel + wa * (3 * relative_[t] + e);  // row 3 rel + e of A's panel
          const double* wt = W + static_cast<std::size_t>(q) * (3 * (t - i) + e);
          const int blocks = std::min(t, end - 1) - i + 1;  // of the lower triangle
          if (contiguous) {  // one run of the row: 3 per block, the last one up to the diagonal
            const int count = 3 * (blocks - 1) + (t < end ? e + 1 : 3);
            double* target = ua + 3 * (s.below[i] - a.first);
            for (int x = 0; x < count; ++x) target[x] -= wt[x];
            continue;
          }
          for (int c = 0; c < blocks; ++c) {
            double* target = ua + 3 * (s.below[i + c] - a.first);
            const int columns = i + c == t ? e + 1 : 3;  // within a diagonal block, its lower triangle
            for (int cc = 0; cc < columns; ++cc) target[cc] -= wt[3 * c + cc];
          }
        }
      i = end;
    }
  }
  // 3. The panels into L's blocks (L_jj as its inverse), where the solves and a separator's
  //    rows find them.
  for (const Supernode& s : supernodes_) {
    const std::size_t w = s.columns();
    const double* U = panels_.data() + s.panel;
    for (int j = s.first; j < s.end; ++j) {
      const int d = 3 * (j - s.first);
      auto L = [&](int row, int b) { return U[d + b + w * row]; };  // L(row, d + b)
      store_inverse(diagonal_inverse_.data() + 9 * j, L(d, 0), L(d + 1, 0), L(d + 2, 0), L(d + 1, 1), L(d + 2, 1),
                    L(d + 2, 2));
      for (int q = column_start_[j], p = 0; q < column_start_[j + 1]; ++q) {
        const int position = s.position(row_[q], p);
        double* l = lower_.data() + 9 * static_cast<std::size_t>(q);  // row-major L_rj
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b) l[3 * a + b] = L(3 * position + a, b);
        keep_single(q, l);
      }
    }
  }
  return -1;
}

// Rows that need only columns eliminated by blocks (a separator's rows need interior columns
// only, a supernode's rows are first reduced by the columns outside supernodes) do not depend
// on one another: they are eliminated Lanes at a time, their scattered rows interleaved (block
// row r: for each of its rows a, the lanes' 3 entries padded to 4), so that each block of L
// updates all lanes in one vector operation per row (a lane whose row lacks the column has
// X_i = 0 and adds nothing). Each lane's X_r for the rows r ≤ k not eliminated here ends as
// block (r, k) of their Schur complement, X_k its diagonal block.
template <int Lanes, class Solved, class Done, class Clear>
void BlockCholesky::eliminate_independent_rows(const double* values, const std::vector<int>& rows, Solved solved,
                                               Done done, Clear clear) {
  constexpr int kWidth = 4 * Lanes, kBlock = 3 * kWidth;
  typedef double W __attribute__((vector_size(32 * Lanes)));  // kWidth doubles
  auto load = [](const double* p) {
    W v;
    std::memcpy(&v, p, sizeof v);
    return v;
  };
  auto store = [](double* p, const W& v) { std::memcpy(p, &v, sizeof v); };
  double* X = lanes_.data();
  std::vector<int>& columns = lane_columns_;
  const int count = static_cast<int>(rows.size());
  for (int first = 0; first < count; first += Lanes) {
    const int lanes = std::min(Lanes, count - first), last = rows[first + lanes - 1];
    const int* k_of = rows.data() + first;  // the lanes' rows, ascending
    int next[Lanes];
    columns.clear();
    for (int j = 0; j < lanes; ++j) {
      const int k = k_of[j];
      next[j] = row_start_[k];
      for (int t = row_start_[k]; t < row_start_[k + 1]; ++t)
        if (solved(column_of_[t])) columns.push_back(column_of_[t]);
      auto put = [&](int r, const double* a) {  // column-major A_rk into lane j of X_r
        for (int row = 0; row < 3; ++row)
          for (int c = 0; c < 3; ++c) X[static_cast<std::size_t>(kBlock) * r + kWidth * row + 4 * j + c] = a[row + 3 * c];
      };
      for (int t = upper_start_[k]; t < upper_start_[k + 1]; ++t)
        put(upper_rows_[t], values + 9 * static_cast<std::size_t>(upper_slots_[t]));
      put(k, values + 9 * static_cast<std::size_t>(diagonal_slot_[k]));
    }
    std::sort(columns.begin(), columns.end());
    columns.erase(std::unique(columns.begin(), columns.end()), columns.end());
    for (int i : columns) {
      double* xi = X + static_cast<std::size_t>(kBlock) * i;
      const double* m = diagonal_inverse_.data() + 9 * i;
      // Lane j of w_b: column b of L_{k_j i}ᵀ, i.e. L_{k_j i}(c, b) at 4 j + c (L_ii⁻¹ X_i).
      const W x0 = load(xi), x1 = load(xi + kWidth), x2 = load(xi + 2 * kWidth);
      const W w0 = m[0] * x0, w1 = m[3] * x0 + m[4] * x1, w2 = m[6] * x0 + m[7] * x1 + m[8] * x2;
      double l0[kWidth], l1[kWidth], l2[kWidth];  // the lanes (GCC cannot subscript a dependent vector type)
      std::memcpy(l0, &w0, sizeof w0);
      std::memcpy(l1, &w1, sizeof w1);
      std::memcpy(l2, &w2, sizeof w2);
      for (int j = 0; j < lanes; ++j) {
        const int end = row_start_[k_of[j] + 1];
        while (next[j] < end && column_of_[next[j]] < i) ++next[j];  // past the columns not solved here
        if (next[j] == end || column_of_[next[j]] != i) continue;
        double* lki = lower_.data() + 9 * static_cast<std::size_t>(row_position_[next[j]++]);
        for (int c = 0; c < 3; ++c) lki[3 * c] = l0[4 * j + c], lki[3 * c + 1] = l1[4 * j + c], lki[3 * c + 2] = l2[4 * j + c];
        keep_single(row_position_[next[j] - 1], lki);
      }
      // X_r −= L_ri L_{k_j i}ᵀ for the rows r ≤ last of column i (rows beyond a lane's own
      // are not read).
      for (int q = column_start_[i]; q < column_start_[i + 1] && row_[q] <= last; ++q) {
        const double* l = lower_.data() + 9 * static_cast<std::size_t>(q);
        double* xr = X + static_cast<std::size_t>(kBlock) * row_[q];
        store(xr, load(xr) - (l[0] * w0 + l[1] * w1 + l[2] * w2));
        store(xr + kWidth, load(xr + kWidth) - (l[3] * w0 + l[4] * w1 + l[5] * w2));
        store(xr + 2 * kWidth, load(xr + 2 * kWidth) - (l[6] * w0 + l[7] * w1 + l[8] * w2));
      }
      std::fill(xi, xi + kBlock, 0.0);
    }
    for (int j = 0; j < lanes; ++j) done(j, k_of[j], static_cast<const double*>(X));
    clear(k_of, lanes, last, columns, X);
  }
}

// Blocks (r, k) for the separator's rows r ≤ k (the upper triangle of its Schur complement's
// block column k) from lane `lane` of X.
template <int Lanes>
void BlockCholesky::store_schur_column(int lane, int k, const double* X) {
  constexpr int kWidth = 4 * Lanes, kBlock = 3 * kWidth;
  const std::size_t ld = 3 * static_cast<std::size_t>(n_ - m_);
  double* s = schur_.data() + ld * 3 * static_cast<std::size_t>(k - m_);
  for (int r = m_; r <= k; ++r) {
    const double* xr = X + static_cast<std::size_t>(kBlock) * r;
    for (int b = 0; b < 3; ++b)
      for (int a = 0; a < 3; ++a) s[ld * b + 3 * (r - m_) + a] = xr[kWidth * a + 4 * lane + b];
  }
}

void BlockCholesky::factorise_separator_rows(const double* values) {
  constexpr int kWidth = 4 * kLanes, kBlock = 3 * kWidth;
  const int s0 = m_;
  auto interior = [s0](int i) { return i < s0; };
  auto into_schur = [this](int lane, int k, const double* X) { store_schur_column<kLanes>(lane, k, X); };
  auto clear = [s0](const int*, int, int last, const std::vector<int>&, double* X) {
    std::fill(X + static_cast<std::size_t>(kBlock) * s0, X + static_cast<std::size_t>(kBlock) * (last + 1), 0.0);
  };
  eliminate_independent_rows<kLanes>(values, separator_rows_, interior, into_schur, clear);
}

// One column, scalar: unknown u at x[S u] (S = 2: one column of two interleaved ones).
// T: L's blocks in double or single precision.
template <int S, class T>
void BlockCholesky::solve_column(const T* __restrict L, double* __restrict x, bool forward, bool backward) const {
  const double* __restrict m = diagonal_inverse_.data();
  const int* __restrict row = row_.data();
  const int* __restrict start = column_start_.data();
  for (int i = 0; forward && i < m_; ++i) {  // forward, as below
    double* xi = x + 3 * S * i;
    const double* d = m + 9 * i;
    const double y0 = d[0] * xi[0], y1 = d[3] * xi[0] + d[4] * xi[S], y2 = d[6] * xi[0] + d[7] * xi[S] + d[8] * xi[2 * S];
    xi[0] = y0, xi[S] = y1, xi[2 * S] = y2;
    for (int q = start[i]; q < start[i + 1]; ++q) {
      const T* l = L + 9 * static_cast<std::size_t>(q);
      double* xr = x + 3 * S * row[q];
      xr[0] -= l[0] * y0 + l[1] * y1 + l[2] * y2;
      xr[S] -= l[3] * y0 + l[4] * y1 + l[5] * y2;
      xr[2 * S] -= l[6] * y0 + l[7] * y1 + l[8] * y2;
    }
  }
  // Backward, L's blocks read in descending order: one descending stream, which the hardware
  // prefetches, where reading each column upwards would jump back at every column.
  for (int i = m_ - 1; backward && i >= 0; --i) {
    double* xi = x + 3 * S * i;
    double s0 = xi[0], s1 = xi[S], s2 = xi[2 * S];
    for (int q = start[i + 1] - 1; q >= start[i]; --q) {
      const T* l = L + 9 * static_cast<std::size_t>(q);
      const double* xr = x + 3 * S * row[q];
      s0 -= l[0] * xr[0] + l[3] * xr[S] + l[6] * xr[2 * S];
      s1 -= l[1] * xr[0] + l[4] * xr[S] + l[7] * xr[2 * S];
      s2 -= l[2] * xr[0] + l[5] * xr[S] + l[8] * xr[2 * S];
    }
    const double* d = m + 9 * i;
    xi[2 * S] = d[8] * s2;
    xi[S] = d[4] * s1 + d[7] * s2;
    xi[0] = d[0] * s0 + d[3] * s1 + d[6] * s2;
  }
}

// M columns (2 or 4), unknown u of all of them together (x[M u + c]): GCC/Clang vector
// extensions make each operation on the M columns one vector operation.
template <int M, class T>
void BlockCholesky::solve_columns(const T* __restrict L, double* __restrict x, bool forward, bool backward) const {
  typedef double V __attribute__((vector_size(8 * M)));
  const double* __restrict m = diagonal_inverse_.data();
  const int* __restrict row = row_.data();
  const int* __restrict start = column_start_.data();
  // Unknown a of block b in all columns (memcpy: unaligned vector loads and stores).
  auto load = [x](int b, int a) {
    V v;
    std::memcpy(&v, x + M * (3 * b + a), sizeof v);
    return v;
  };
  auto store = [x](int b, int a, const V& v) { std::memcpy(x + M * (3 * b + a), &v, sizeof v); };
  // Forward, L y = b, by columns: y_i = L_ii⁻¹ b_i, then b_r −= L_ri y_i (the interior columns
  // only: the separator's rows are left as b_S − L_SI y_I).
  for (int i = 0; forward && i < m_; ++i) {
    const double* d = m + 9 * i;
    const V b0 = load(i, 0), b1 = load(i, 1), b2 = load(i, 2);
    const V y0 = d[0] * b0, y1 = d[3] * b0 + d[4] * b1, y2 = d[6] * b0 + d[7] * b1 + d[8] * b2;
    store(i, 0, y0), store(i, 1, y1), store(i, 2, y2);
    for (int q = start[i]; q < start[i + 1]; ++q) {
      const T* l = L + 9 * static_cast<std::size_t>(q);
      const int r = row[q];
      store(r, 0, load(r, 0) - (l[0] * y0 + l[1] * y1 + l[2] * y2));
      store(r, 1, load(r, 1) - (l[3] * y0 + l[4] * y1 + l[5] * y2));
      store(r, 2, load(r, 2) - (l[6] * y0 + l[7] * y1 + l[8] * y2));
    }
  }
  // Backward, Lᵀ x = y: x_i = L_ii⁻ᵀ (y_i − Σ_r L_riᵀ x_r), L read in descending order (as
  // in solve_column).
  for (int i = m_ - 1; backward && i >= 0; --i) {
    V s0 = load(i, 0), s1 = load(i, 1), s2 = load(i, 2);
    for (int q = start[i + 1] - 1; q >= start[i]; --q) {
      const T* l = L + 9 * static_cast<std::size_t>(q);
      const int r = row[q];
      const V r0 = load(r, 0), r1 = load(r, 1), r2 = load(r, 2);
      s0 -= l[0] * r0 + l[3] * r1 + l[6] * r2;
      s1 -= l[1] * r0 + l[4] * r1 + l[7] * r2;
      s2 -= l[2] * r0 + l[5] * r1 + l[8] * r2;
    }
    const double* d = m + 9 * i;
    store(i, 2, d[8] * s2);
    store(i, 1, d[4] * s1 + d[7] * s2);
    store(i, 0, d[0] * s0 + d[3] * s1 + d[6] * s2);
  }
}

void BlockCholesky::require_factor(bool whole) const {
  if (n_ < 0) throw SolveError("block Cholesky: solve before factorise");
  if (whole && m_ != n_) throw SolveError("block Cholesky: a factor with a separator is solved by forward and backward");
}

void BlockCholesky::solve(double* x, int columns, Precision p) const {
  require_factor(true);
  sweep(x, columns, true, true, p);
}

void BlockCholesky::sweep(double* x, int columns, bool forward, bool backward, Precision p) const {
  require_factor(false);
  if (columns != 1 && columns != 2 && columns != 4)
    throw SolveError("block Cholesky: 1, 2 or 4 interleaved right-hand sides");
  PetscLogEventBegin(events().solve, 0, 0, 0, 0);
  auto pass = [&](const auto* L) {
    if (columns == 1) solve_column<1>(L, x, forward, backward);
    else if (columns == 2) solve_columns<2>(L, x, forward, backward);
    else solve_columns<4>(L, x, forward, backward);
  };
  if (reads_single(p)) pass(lower_single_.data());
  else pass(lower_.data());
  PetscLogEventEnd(events().solve, 0, 0, 0, 0);
}

void BlockCholesky::solve_one_of_two(double* x, int column, Precision p) const {
  require_factor(true);
  if (column != 0 && column != 1) throw SolveError("block Cholesky: column 0 or 1 of two");
  PetscLogEventBegin(events().solve, 0, 0, 0, 0);
  if (reads_single(p)) solve_column<2>(lower_single_.data(), x + column, true, true);
  else solve_column<2>(lower_.data(), x + column, true, true);
  PetscLogEventEnd(events().solve, 0, 0, 0, 0);
}

void BlockCholesky::solve(const double* const* b, double* const* x, int columns) const {
  if (columns < 1 || columns > 4) throw SolveError("block Cholesky: at most 4 right-hand sides at once");
  if (columns == 1) {
    if (x[0] != b[0]) std::memcpy(x[0], b[0], 3 * static_cast<std::size_t>(n_) * sizeof(double));
    return solve(x[0], 1);
  }
  const int width = columns == 2 ? 2 : 4;  // three columns are solved as four, one of them zero
  const int unknowns = 3 * n_;
  columns_.assign(static_cast<std::size_t>(unknowns) * width, 0.0);
  double* w = columns_.data();
  for (int c = 0; c < columns; ++c)
    for (int u = 0; u < unknowns; ++u) w[width * u + c] = b[c][u];
  solve(w, width);
  for (int c = 0; c < columns; ++c)
    for (int u = 0; u < unknowns; ++u) x[c][u] = w[width * u + c];
}

namespace {

// y = A x for M (1 or 2) interleaved columns: unknown u of all columns in one V.
template <int M>
void multiply_blocks(int n, const PetscInt* ia, const PetscInt* ja, const double* values, const double* x, double* y) {
  typedef double Pair __attribute__((vector_size(16)));
  using V = std::conditional_t<M == 1, double, Pair>;
  auto get = [](const double* v, int b, int a) {
    V u;
    std::memcpy(&u, v + M * (3 * b + a), sizeof u);
    return u;
  };
  auto add = [y](int b, int a, const V& v) {
    V sum;
    std::memcpy(&sum, y + M * (3 * b + a), sizeof sum);
    sum += v;
    std::memcpy(y + M * (3 * b + a), &sum, sizeof sum);
  };
  std::fill(y, y + 3 * M * static_cast<std::size_t>(n), 0.0);
  for (int r = 0; r < n; ++r) {
    const V xr0 = get(x, r, 0), xr1 = get(x, r, 1), xr2 = get(x, r, 2);
    V yr0 = get(y, r, 0), yr1 = get(y, r, 1), yr2 = get(y, r, 2);
    for (PetscInt s = ia[r]; s < ia[r + 1]; ++s) {
      const int c = static_cast<int>(ja[s]);
      const double* v = values + 9 * static_cast<std::size_t>(s);  // A(a, b) at v[a + 3 b]
      const V xc0 = get(x, c, 0), xc1 = get(x, c, 1), xc2 = get(x, c, 2);
      yr0 += v[0] * xc0 + v[3] * xc1 + v[6] * xc2;
      yr1 += v[1] * xc0 + v[4] * xc1 + v[7] * xc2;
      yr2 += v[2] * xc0 + v[5] * xc1 + v[8] * xc2;
      if (c != r) {  // the lower triangle's block A_cr = A_rcᵀ
        add(c, 0, v[0] * xr0 + v[1] * xr1 + v[2] * xr2);
        add(c, 1, v[3] * xr0 + v[4] * xr1 + v[5] * xr2);
        add(c, 2, v[6] * xr0 + v[7] * xr1 + v[8] * xr2);
      }
    }
    std::memcpy(y + 3 * M * r, &yr0, sizeof yr0);
    std::memcpy(y + 3 * M * r + M, &yr1, sizeof yr1);
    std::memcpy(y + 3 * M * r + 2 * M, &yr2, sizeof yr2);
  }
}

}  // namespace

void multiply_symmetric_blocks(int n, const PetscInt* ia, const PetscInt* ja, const double* values, const double* x,
                               double* y, int columns) {
  if (columns == 1) multiply_blocks<1>(n, ia, ja, values, x, y);
  else if (columns == 2) multiply_blocks<2>(n, ia, ja, values, x, y);
  else throw SolveError("symmetric block product: 1 or 2 interleaved columns");
}

namespace {

// f(n, ia, ja, values) on the block CSR storage of the sequential SBAIJ A.
template <class F>
void with_symmetric_blocks(Mat A, F&& f) {
  PetscInt rows;
  const PetscInt *ia, *ja;
  PetscBool done;
  THICKEN_PETSC_CALL(MatGetRowIJ(A, 0, PETSC_FALSE, PETSC_TRUE, &rows, &ia, &ja, &done));
  if (!done) throw SolveError("two-column product: no block pattern of the SBAIJ matrix");
  PetscScalar* values;
  THICKEN_PETSC_CALL(MatSeqSBAIJGetArray(A, &values));
  f(static_cast<int>(rows), ia, ja, values);
  THICKEN_PETSC_CALL(MatSeqSBAIJRestoreArray(A, &values));
  THICKEN_PETSC_CALL(MatRestoreRowIJ(A, 0, PETSC_FALSE, PETSC_TRUE, &rows, &ia, &ja, &done));
}

}  // namespace

void multiply_symmetric_blocks(Mat A, const double* x, double* y, int columns) {
  with_symmetric_blocks(A, [&](int n, const PetscInt* ia, const PetscInt* ja, const double* values) {
    multiply_symmetric_blocks(n, ia, ja, values, x, y, columns);
  });
}

PetscErrorCode multiply_symmetric_blocks(Mat A, Vec x, Vec y) {
  return guarded("symmetric block product", [&] {
    with_arrays(x, y, [&](const PetscScalar* in, PetscScalar* out) {
      with_symmetric_blocks(A, [&](int n, const PetscInt* ia, const PetscInt* ja, const double* values) {
        multiply_symmetric_blocks(n, ia, ja, values, in, out, 1);
        // For -log_view: 18 flops per stored block, twice for those off the diagonal.
        THICKEN_PETSC_CALL(PetscLogFlops(18.0 * (2.0 * static_cast<double>(ia[n]) - n)));
      });
    });
  });
}

}  // namespace thicken
