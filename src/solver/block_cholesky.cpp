#include "thicken/block_cholesky.hpp"
#include "petsc_check.hpp"
#include <petscblaslapack.h>
#include <algorithm>
#include <cmath>
#include <cstring>

namespace thicken {

namespace {

// -log_view events: the numeric factorisation, and the triangular solves (one event per pass
// over L, whatever the number of columns).
const FactorEvents& events() {
  static const FactorEvents e("BlockCholFactor", "BlockCholSolve");
  return e;
}

// Separator rows eliminated together (factorise_separator_rows). At N = 4·10⁴ on 2 ranks 4 and
// 8 were alike, 16 slower (docs/performance.md).
constexpr int kLanes = 8;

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

void BlockCholesky::analyse(int n, const PetscInt* ia, const PetscInt* ja, int interior, int dense_root) {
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
  // Without a separator, the chain at the top of the elimination tree (a nested dissection's
  // last separator, whose rows of L are dense) is factorised densely when it has at least
  // dense_root block rows: its Schur complement is formed as a separator's, LAPACK factorises
  // it (potrf) in place of the block updates among its rows, and the result is written into L,
  // so that the solves are unchanged.
  int chain = 0;
  if (m == n && n > 0) {
    chain = 1;
    while (chain < n && parent[n - chain - 1] == n - chain) ++chain;
  }
  root_ = m == n && dense_root > 0 && chain >= dense_root && chain < n ? n - chain : n;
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
  lower_.assign(9 * row_.size(), 0.0);
  diagonal_inverse_.assign(9 * static_cast<std::size_t>(n), 0.0);
  work_.assign(12 * static_cast<std::size_t>(n), 0.0);
  const std::size_t separator = 3 * static_cast<std::size_t>(n - std::min(m, root_));
  schur_.assign(separator * separator, 0.0);
  const int lanes = m < n ? kLanes : 1;  // a dense root's rows go one at a time
  lanes_.assign(separator > 0 ? 12 * static_cast<std::size_t>(lanes) * n : 0, 0.0);
  m_ = m;
  n_ = n;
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
  for (int k = 0; k < std::min(m_, root_); ++k) {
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
  if (root_ < n_) return factorise_dense_root(values);
  if (m_ < n_) factorise_separator_rows<kLanes>(values, m_);
  return -1;
}

int BlockCholesky::factorise_dense_root(const double* values) {
  // One row at a time: in the dissection's order the root's rows share few columns (8 together
  // were no faster than the plain elimination, docs/performance.md).
  factorise_separator_rows<1>(values, root_);
  const int size = 3 * (n_ - root_);
  PetscBLASInt n = size, info = 0;
  LAPACKpotrf_("U", &n, schur_.data(), &n, &info);
  if (info != 0) {
    const int k = root_ + (info > 0 ? static_cast<int>(info - 1) / 3 : 0);
    std::fill(lanes_.begin(), lanes_.end(), 0.0);
    failure_ = pivot_failure(k, n_);
    return k;
  }
  // L_rj = U_jrᵀ for the root's columns j (U = chol(Ŝ) upper, column-major, at U(a, b) =
  // schur_[a + size b]); L_jj is kept as its inverse, as factorise_rows keeps it.
  auto U = [&](int a, int b) { return schur_[static_cast<std::size_t>(a) + static_cast<std::size_t>(size) * b]; };
  for (int j = root_; j < n_; ++j) {
    const int u = 3 * (j - root_);
    store_inverse(diagonal_inverse_.data() + 9 * j, U(u, u), U(u, u + 1), U(u, u + 2), U(u + 1, u + 1),
                  U(u + 1, u + 2), U(u + 2, u + 2));
    for (int q = column_start_[j]; q < column_start_[j + 1]; ++q) {
      const int v = 3 * (row_[q] - root_);
      double* l = lower_.data() + 9 * static_cast<std::size_t>(q);  // row-major L_rj
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) l[3 * a + b] = U(u + b, v + a);
    }
  }
  return -1;
}

// The separator rows need interior columns only, so they do not depend on one another: they
// are eliminated kLanes at a time, their scattered rows interleaved (block row r: for each of
// its rows a, the lanes' 3 entries padded to 4), so that each block of L updates all lanes in
// one vector operation per row (a lane whose row lacks the column has X_i = 0 and adds
// nothing). Each lane's X_r for the separator rows r ≤ k ends as block (r, k) of the Schur
// complement A_SS − L_SI L_SIᵀ, X_k its diagonal block.
template <int Lanes>
void BlockCholesky::factorise_separator_rows(const double* values, int s0) {
  constexpr int kWidth = 4 * Lanes, kBlock = 3 * kWidth;
  typedef double W __attribute__((vector_size(32 * Lanes)));  // kWidth doubles
  auto load = [](const double* p) {
    W v;
    std::memcpy(&v, p, sizeof v);
    return v;
  };
  auto store = [](double* p, const W& v) { std::memcpy(p, &v, sizeof v); };
  double* X = lanes_.data();
  const std::size_t ld = 3 * static_cast<std::size_t>(n_ - s0);
  std::vector<int> columns;
  for (int first = s0; first < n_; first += Lanes) {
    const int lanes = std::min(Lanes, n_ - first), last = first + lanes - 1;
    int next[Lanes];
    columns.clear();
    for (int j = 0; j < lanes; ++j) {
      const int k = first + j;
      next[j] = row_start_[k];
      // The columns before the separator (a dense root's rows of L also have its own).
      columns.insert(columns.end(), column_of_.begin() + row_start_[k],
                     std::lower_bound(column_of_.begin() + row_start_[k], column_of_.begin() + row_start_[k + 1], s0));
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
        const int k = first + j;
        if (next[j] == row_start_[k + 1] || column_of_[next[j]] != i) continue;
        double* lki = lower_.data() + 9 * static_cast<std::size_t>(row_position_[next[j]++]);
        for (int c = 0; c < 3; ++c) lki[3 * c] = l0[4 * j + c], lki[3 * c + 1] = l1[4 * j + c], lki[3 * c + 2] = l2[4 * j + c];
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
    for (int j = 0; j < lanes; ++j) {
      const int k = first + j;
      double* s = schur_.data() + ld * 3 * static_cast<std::size_t>(k - s0);
      for (int r = s0; r <= k; ++r) {
        const double* xr = X + static_cast<std::size_t>(kBlock) * r;
        for (int b = 0; b < 3; ++b)
          for (int a = 0; a < 3; ++a) s[ld * b + 3 * (r - s0) + a] = xr[kWidth * a + 4 * j + b];
      }
    }
    std::fill(X + static_cast<std::size_t>(kBlock) * s0, X + static_cast<std::size_t>(kBlock) * (last + 1), 0.0);
  }
}

// One column, scalar.
void BlockCholesky::solve_column(double* __restrict x, bool forward, bool backward) const {
  const double* __restrict m = diagonal_inverse_.data();
  const double* __restrict L = lower_.data();
  const int* __restrict row = row_.data();
  const int* __restrict start = column_start_.data();
  for (int i = 0; forward && i < m_; ++i) {  // forward, as below
    double* xi = x + 3 * i;
    const double* d = m + 9 * i;
    const double y0 = d[0] * xi[0], y1 = d[3] * xi[0] + d[4] * xi[1], y2 = d[6] * xi[0] + d[7] * xi[1] + d[8] * xi[2];
    xi[0] = y0, xi[1] = y1, xi[2] = y2;
    for (int q = start[i]; q < start[i + 1]; ++q) {
      const double* l = L + 9 * static_cast<std::size_t>(q);
      double* xr = x + 3 * row[q];
      xr[0] -= l[0] * y0 + l[1] * y1 + l[2] * y2;
      xr[1] -= l[3] * y0 + l[4] * y1 + l[5] * y2;
      xr[2] -= l[6] * y0 + l[7] * y1 + l[8] * y2;
    }
  }
  for (int i = m_ - 1; backward && i >= 0; --i) {  // backward
    double* xi = x + 3 * i;
    double s0 = xi[0], s1 = xi[1], s2 = xi[2];
    for (int q = start[i]; q < start[i + 1]; ++q) {
      const double* l = L + 9 * static_cast<std::size_t>(q);
      const double* xr = x + 3 * row[q];
      s0 -= l[0] * xr[0] + l[3] * xr[1] + l[6] * xr[2];
      s1 -= l[1] * xr[0] + l[4] * xr[1] + l[7] * xr[2];
      s2 -= l[2] * xr[0] + l[5] * xr[1] + l[8] * xr[2];
    }
    const double* d = m + 9 * i;
    xi[2] = d[8] * s2;
    xi[1] = d[4] * s1 + d[7] * s2;
    xi[0] = d[0] * s0 + d[3] * s1 + d[6] * s2;
  }
}

// M columns (2 or 4), unknown u of all of them together (x[M u + c]): GCC/Clang vector
// extensions make each operation on the M columns one vector operation.
template <int M>
void BlockCholesky::solve_columns(double* __restrict x, bool forward, bool backward) const {
  typedef double V __attribute__((vector_size(8 * M)));
  const double* __restrict m = diagonal_inverse_.data();
  const double* __restrict L = lower_.data();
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
      const double* l = L + 9 * static_cast<std::size_t>(q);
      const int r = row[q];
      store(r, 0, load(r, 0) - (l[0] * y0 + l[1] * y1 + l[2] * y2));
      store(r, 1, load(r, 1) - (l[3] * y0 + l[4] * y1 + l[5] * y2));
      store(r, 2, load(r, 2) - (l[6] * y0 + l[7] * y1 + l[8] * y2));
    }
  }
  // Backward, Lᵀ x = y: x_i = L_ii⁻ᵀ (y_i − Σ_r L_riᵀ x_r).
  for (int i = m_ - 1; backward && i >= 0; --i) {
    V s0 = load(i, 0), s1 = load(i, 1), s2 = load(i, 2);
    for (int q = start[i]; q < start[i + 1]; ++q) {
      const double* l = L + 9 * static_cast<std::size_t>(q);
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

void BlockCholesky::solve(double* x, int columns) const {
  if (m_ != n_) throw SolveError("block Cholesky: a factor with a separator is solved by forward and backward");
  sweep(x, columns, true, true);
}

void BlockCholesky::sweep(double* x, int columns, bool forward, bool backward) const {
  if (n_ < 0) throw SolveError("block Cholesky: solve before factorise");
  if (columns != 1 && columns != 2 && columns != 4)
    throw SolveError("block Cholesky: 1, 2 or 4 interleaved right-hand sides");
  PetscLogEventBegin(events().solve, 0, 0, 0, 0);
  if (columns == 1) solve_column(x, forward, backward);
  else if (columns == 2) solve_columns<2>(x, forward, backward);
  else solve_columns<4>(x, forward, backward);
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

void multiply_symmetric_blocks(int n, const PetscInt* ia, const PetscInt* ja, const double* values,
                               const double* const x[2], double* const y[2], std::vector<double>& work) {
  typedef double V __attribute__((vector_size(16)));  // unknown u of both columns
  auto in = [&](int b, int a) { return V{x[0][3 * b + a], x[1][3 * b + a]}; };
  work.assign(6 * static_cast<std::size_t>(n), 0.0);  // y interleaved, unknown by unknown
  double* w = work.data();
  auto get = [w](int b, int a) {
    V v;
    std::memcpy(&v, w + 2 * (3 * b + a), sizeof v);
    return v;
  };
  auto add = [w](int b, int a, const V& v) {
    V sum;
    std::memcpy(&sum, w + 2 * (3 * b + a), sizeof sum);
    sum += v;
    std::memcpy(w + 2 * (3 * b + a), &sum, sizeof sum);
  };
  for (int r = 0; r < n; ++r) {
    const V xr0 = in(r, 0), xr1 = in(r, 1), xr2 = in(r, 2);
    V yr0 = get(r, 0), yr1 = get(r, 1), yr2 = get(r, 2);
    for (PetscInt s = ia[r]; s < ia[r + 1]; ++s) {
      const int c = static_cast<int>(ja[s]);
      const double* v = values + 9 * static_cast<std::size_t>(s);  // A(a, b) at v[a + 3 b]
      const V xc0 = in(c, 0), xc1 = in(c, 1), xc2 = in(c, 2);
      yr0 += v[0] * xc0 + v[3] * xc1 + v[6] * xc2;
      yr1 += v[1] * xc0 + v[4] * xc1 + v[7] * xc2;
      yr2 += v[2] * xc0 + v[5] * xc1 + v[8] * xc2;
      if (c != r) {  // the lower triangle's block A_cr = A_rcᵀ
        add(c, 0, v[0] * xr0 + v[1] * xr1 + v[2] * xr2);
        add(c, 1, v[3] * xr0 + v[4] * xr1 + v[5] * xr2);
        add(c, 2, v[6] * xr0 + v[7] * xr1 + v[8] * xr2);
      }
    }
    std::memcpy(w + 6 * r, &yr0, sizeof yr0);
    std::memcpy(w + 6 * r + 2, &yr1, sizeof yr1);
    std::memcpy(w + 6 * r + 4, &yr2, sizeof yr2);
  }
  for (int u = 0; u < 3 * n; ++u) y[0][u] = work[2 * u], y[1][u] = work[2 * u + 1];
}

void multiply_symmetric_blocks(Mat A, Vec const x[2], Vec const y[2], std::vector<double>& work) {
  PetscInt rows;
  const PetscInt *ia, *ja;
  PetscBool done;
  check(MatGetRowIJ(A, 0, PETSC_FALSE, PETSC_TRUE, &rows, &ia, &ja, &done), "MatGetRowIJ");
  if (!done) throw SolveError("two-column product: no block pattern of the SBAIJ matrix");
  PetscScalar* values;
  check(MatSeqSBAIJGetArray(A, &values), "MatSeqSBAIJGetArray");
  const PetscScalar* in[2];
  PetscScalar* out[2];
  for (int c = 0; c < 2; ++c) {
    check(VecGetArrayRead(x[c], &in[c]), "VecGetArrayRead");
    check(VecGetArrayWrite(y[c], &out[c]), "VecGetArrayWrite");
  }
  multiply_symmetric_blocks(static_cast<int>(rows), ia, ja, values, in, out, work);
  for (int c = 0; c < 2; ++c) {
    check(VecRestoreArrayRead(x[c], &in[c]), "VecRestoreArrayRead");
    check(VecRestoreArrayWrite(y[c], &out[c]), "VecRestoreArrayWrite");
  }
  check(MatSeqSBAIJRestoreArray(A, &values), "MatSeqSBAIJRestoreArray");
  check(MatRestoreRowIJ(A, 0, PETSC_FALSE, PETSC_TRUE, &rows, &ia, &ja, &done), "MatRestoreRowIJ");
}

namespace {

BlockCholesky* context(PC pc) { return shell_context<BlockCholesky>(pc); }

PetscErrorCode set_up(PC pc) {
  return guarded("BlockCholesky", [&] {
    Mat A, P;
    check(PCGetOperators(pc, &A, &P), "PCGetOperators");
    PetscBool sbaij = PETSC_FALSE;
    check(PetscObjectTypeCompare((PetscObject)P, MATSEQSBAIJ, &sbaij), "PetscObjectTypeCompare");
    PetscInt bs;
    check(MatGetBlockSize(P, &bs), "MatGetBlockSize");
    if (!sbaij || bs != 3) throw SolveError("block Cholesky: the matrix must be sequential SBAIJ with 3×3 blocks");
    BlockCholesky* f = context(pc);
    if (!f->analysed()) {
      PetscInt rows;
      const PetscInt *ia, *ja;
      PetscBool done;
      check(MatGetRowIJ(P, 0, PETSC_FALSE, PETSC_TRUE, &rows, &ia, &ja, &done), "MatGetRowIJ");
      if (!done) throw SolveError("block Cholesky: MatGetRowIJ gave no block pattern");
      f->analyse(static_cast<int>(rows), ia, ja);
      check(MatRestoreRowIJ(P, 0, PETSC_FALSE, PETSC_TRUE, &rows, &ia, &ja, &done), "MatRestoreRowIJ");
    }
    PetscScalar* values;
    check(MatSeqSBAIJGetArray(P, &values), "MatSeqSBAIJGetArray");
    const int failed_row = f->factorise(values);
    check(MatSeqSBAIJRestoreArray(P, &values), "MatSeqSBAIJRestoreArray");
    check(PCSetFailedReason(pc, failed_row < 0 ? PC_NOERROR : PC_FACTOR_NUMERIC_ZEROPIVOT), "PCSetFailedReason");
  });
}

PetscErrorCode apply(PC pc, Vec b, Vec x) {
  return guarded("BlockCholesky", [&] {
    check(VecCopy(b, x), "VecCopy");
    PetscScalar* a;
    check(VecGetArray(x, &a), "VecGetArray");
    context(pc)->solve(a, 1);
    check(VecRestoreArray(x, &a), "VecRestoreArray");
  });
}

// The columns of the dense B in one pass, into X.
PetscErrorCode apply_columns(PC pc, Mat B, Mat X) {
  return guarded("BlockCholesky", [&] {
    PetscInt rows;
    check(MatGetSize(B, &rows, nullptr), "MatGetSize");
    BlockCholesky* f = context(pc);
    if (rows != 3 * f->blocks()) throw SolveError("block Cholesky: right-hand sides of another size");
    with_dense_columns(B, X, "block Cholesky",
                       [&](const double* const* b, double* const* x, int columns) { f->solve(b, x, columns); });
  });
}

}  // namespace

void use_block_cholesky(PC pc, BlockCholesky* f) { make_shell(pc, f, kBlockCholeskyName, set_up, apply, apply_columns); }

}  // namespace thicken
