// Times the separator tree's front solves (solver/dense_cholesky.hpp): a forward and a
// backward half on a front of n unknowns with p own, 1 and 2 interleaved columns, by the
// interleaved kernels from the double factor and from its single-precision copy, and by BLAS
// (the blocked U⁻ᵀ, gemm, trsm) on column-major vectors. Minimum of 30 repetitions each.
// Usage: bench_front_kernels [n p]…  (default: 1707 1707 2559 853, the root front on 2 ranks
// and a front below the root on slabs, at N = 10⁵).
#include "dense_cholesky.hpp"
#include <petscsys.h>
#include <petscblaslapack.h>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

using namespace thicken;

namespace {

template <class F>
double best_ms(F&& run) {
  double best = 1e30;
  for (int r = 0; r < 30; ++r) {
    const auto start = std::chrono::steady_clock::now();
    run();
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  return 1e3 * best;
}

void time_front(int n, int p) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> coupling(-1e-3, 1e-3);
  std::vector<double> F(static_cast<std::size_t>(n) * n);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i <= j; ++i) F[i + static_cast<std::size_t>(n) * j] = i == j ? 1.0 + 1e-3 * n : coupling(rng);
  DenseCholesky factor;  // as the tree does: U_oo, then U_or = U_oo⁻ᵀ F_or
  if (factor.factorise(p, F.data(), n) != 0) std::abort();
  if (p < n) factor.solve_transposed(p, n - p, F.data(), n, F.data() + static_cast<std::size_t>(n) * p, n);
  std::vector<float> single(static_cast<std::size_t>(p) * n, 0.0f);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < std::min(p, j + 1); ++i)
      single[i + static_cast<std::size_t>(p) * j] = static_cast<float>(F[i + static_cast<std::size_t>(n) * j]);
  for (const int M : {1, 2}) {
    std::vector<double> x(static_cast<std::size_t>(n) * M, 1.0), y = x;
    const double d = best_ms([&] {
      front_forward(n, p, F.data(), n, x.data(), M);
      front_backward(n, p, F.data(), n, x.data(), M);
    });
    const double s = best_ms([&] {
      front_forward(n, p, single.data(), p, x.data(), M);
      front_backward(n, p, single.data(), p, x.data(), M);
    });
    const PetscBLASInt pp = p, rr = n - p, ld = n, m = M;
    const double one = 1, minus_one = -1;
    const double* Uor = F.data() + static_cast<std::size_t>(n) * p;
    const double b = best_ms([&] {
      factor.solve_transposed(p, M, F.data(), n, y.data(), n);
      if (rr > 0) BLASgemm_("T", "N", &rr, &m, &pp, &minus_one, Uor, &ld, y.data(), &ld, &one, y.data() + p, &ld);
      if (rr > 0) BLASgemm_("N", "N", &pp, &m, &rr, &minus_one, Uor, &ld, y.data() + p, &ld, &one, y.data(), &ld);
      BLAStrsm_("L", "U", "N", "N", &pp, &m, &one, F.data(), &ld, y.data(), &ld);
    });
    const double flops = 2.0 * M * (static_cast<double>(p) * p + 2.0 * p * (n - p));
    std::printf("front n = %d, p = %d, %d column(s): BLAS %.3f ms, interleaved double %.3f ms (%.1f Gflop/s), "
                "single copy %.3f ms (%.1f Gflop/s)\n",
                n, p, M, b, d, 1e-6 * flops / d, s, 1e-6 * flops / s);
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> sizes = {1707, 1707, 2559, 853};
  if (argc > 1) sizes.assign(argc - 1, 0);
  for (int a = 1; a < argc; ++a) sizes[a - 1] = std::atoi(argv[a]);
  for (std::size_t k = 0; k + 1 < sizes.size(); k += 2) {
    if (sizes[k + 1] < 1 || sizes[k + 1] > sizes[k]) {
      std::fprintf(stderr, "bench_front_kernels: each front is n p with 1 <= p <= n\n");
      return 2;
    }
    time_front(sizes[k], sizes[k + 1]);
  }
}
