#include "lockstep_cg.hpp"
#include <cmath>
#include <cstring>

namespace thicken {

namespace {

typedef double V __attribute__((vector_size(16)));  // unknown u of both columns

V load(const double* a, std::size_t u) {
  V v;
  std::memcpy(&v, a + 2 * u, sizeof v);
  return v;
}
void store(double* a, std::size_t u, const V& v) { std::memcpy(a + 2 * u, &v, sizeof v); }

// s[c] = Σ_u a[2u + c] b[2u + c] for both columns, summed over the ranks (four partial sums,
// so that the additions do not wait on one another).
void dot(MPI_Comm comm, std::size_t unknowns, const double* a, const double* b, double s[2]) {
  V sum[4] = {};
  std::size_t u = 0;
  for (; u + 4 <= unknowns; u += 4)
    for (int k = 0; k < 4; ++k) sum[k] += load(a, u + k) * load(b, u + k);
  for (; u < unknowns; ++u) sum[0] += load(a, u) * load(b, u);
  const V total = (sum[0] + sum[1]) + (sum[2] + sum[3]);
  s[0] = total[0], s[1] = total[1];
  MPI_Allreduce(MPI_IN_PLACE, s, 2, MPI_DOUBLE, MPI_SUM, comm);
}

// f(i, c) for the entries i of the columns c in use: both in one interleaved pass, or one.
template <class F>
void for_columns(std::size_t unknowns, const bool use[2], F&& f) {
  if (use[0] && use[1]) {
    for (std::size_t u = 0; u < unknowns; ++u) f(2 * u, 0), f(2 * u + 1, 1);
    return;
  }
  for (int c = 0; c < 2; ++c)
    if (use[c])
      for (std::size_t u = 0; u < unknowns; ++u) f(2 * u + c, c);
}

}  // namespace

LockstepResult LockstepCG::solve(MPI_Comm comm, std::size_t unknowns, const double* b, double* x,
                                 const bool warm_start[2], double tolerance, int max_iterations,
                                 TwoColumnOperator& op) {
  const std::size_t size = 2 * unknowns;
  for (auto* v : {&r_, &z_, &p_, &w_}) v->resize(size);
  double *r = r_.data(), *z = z_.data(), *p = p_.data(), *w = w_.data();
  LockstepResult out;
  double s[2], bnorm[2], rnorm[2], target[2], rho[2] = {0, 0};
  bool warm[2], cold[2], active[2];
  dot(comm, unknowns, b, b, s);
  for (int c = 0; c < 2; ++c) bnorm[c] = std::sqrt(s[c]), warm[c] = warm_start[c] && bnorm[c] > 0;
  if (warm[0] || warm[1]) {
    op.multiply(x, w, warm);
    for_columns(unknowns, warm, [&](std::size_t i, int) { r[i] = b[i] - w[i]; });
    dot(comm, unknowns, r, r, s);
  }
  for (int c = 0; c < 2; ++c) {
    rnorm[c] = warm[c] ? std::sqrt(s[c]) : bnorm[c];
    cold[c] = !warm[c] || rnorm[c] > bnorm[c];  // not from a start worse than none
    if (cold[c]) rnorm[c] = bnorm[c];
    target[c] = tolerance * bnorm[c];
    active[c] = rnorm[c] > target[c];
  }
  for_columns(unknowns, cold, [&](std::size_t i, int) { x[i] = 0, r[i] = b[i]; });
  for (int it = 1; (active[0] || active[1]) && it <= max_iterations; ++it) {
    op.precondition(r, z, active);
    double rz[2], pw[2], alpha[2] = {0, 0};
    dot(comm, unknowns, r, z, rz);
    if (it == 1) {
      for_columns(unknowns, active, [&](std::size_t i, int) { p[i] = z[i]; });
    } else {
      const double beta[2] = {rz[0] / rho[0], rz[1] / rho[1]};
      for_columns(unknowns, active, [&](std::size_t i, int c) { p[i] = z[i] + beta[c] * p[i]; });
    }
    op.multiply(p, w, active);
    dot(comm, unknowns, p, w, pw);
    for (int c = 0; c < 2; ++c) {
      if (!active[c]) continue;
      if (!(pw[c] > 0) || !std::isfinite(rz[c])) return out;  // breakdown: not SPD, or a NaN
      rho[c] = rz[c];
      alpha[c] = rz[c] / pw[c];
    }
    // x += α p, r −= α w, and |r|² with them.
    double rr[2] = {0, 0};
    if (active[0] && active[1]) {
      const V a = {alpha[0], alpha[1]};
      V sum[2] = {};
      for (std::size_t u = 0; u < unknowns; ++u) {
        store(x, u, load(x, u) + a * load(p, u));
        const V ru = load(r, u) - a * load(w, u);
        store(r, u, ru);
        sum[u & 1] += ru * ru;
      }
      const V total = sum[0] + sum[1];
      rr[0] = total[0], rr[1] = total[1];
    } else {  // one column, its |r|² in two local partial sums (not through rr[c] in memory)
      const int c = active[0] ? 0 : 1;
      const double a = alpha[c];
      double sum[2] = {0, 0};
      for (std::size_t u = 0; u < unknowns; ++u) {
        const std::size_t i = 2 * u + c;
        x[i] += a * p[i];
        r[i] -= a * w[i];
        sum[u & 1] += r[i] * r[i];
      }
      rr[c] = sum[0] + sum[1];
    }
    MPI_Allreduce(MPI_IN_PLACE, rr, 2, MPI_DOUBLE, MPI_SUM, comm);
    for (int c = 0; c < 2; ++c) {
      if (!active[c]) continue;
      rnorm[c] = std::sqrt(rr[c]);
      out.iterations[c] = it;
      if (rnorm[c] <= target[c]) active[c] = false;
    }
  }
  out.converged = !active[0] && !active[1];
  out.residual[0] = rnorm[0], out.residual[1] = rnorm[1];
  return out;
}

}  // namespace thicken
