// Test systems for the factorisations across ranks (MUMPS, subdomain Cholesky): an m × m
// lattice of particles with 3 unknowns each, in SBAIJ with 3×3 blocks, with helpers for its
// right-hand sides and residuals; a chain of lubricated particles assembled through the
// resistance solver; and the check that the solver refuses an option's value.
#pragma once
#include "thicken/drag.hpp"
#include "thicken/lubrication.hpp"
#include "thicken/petsc_solver.hpp"
#include "mpi_world.hpp"
#include <gtest/gtest.h>
#include <petscmat.h>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace thicken_test {

// The particles are numbered row by row and split into contiguous ranges over the ranks of
// comm: every lattice bond (and with `diagonals` every diagonal bond) couples its two
// particles by [K −K; −K K] with K symmetric positive definite and varying, and each particle
// has its own drag `drag` · diag(1, 2, 0.5), particle `odd` (if any) drag `odd_drag` instead.
inline Mat lattice(int m, bool diagonals, double drag = 1.0, MPI_Comm comm = PETSC_COMM_WORLD, PetscInt odd = -1,
                   double odd_drag = 0) {
  int size = 1, rank = 0;
  MPI_Comm_size(comm, &size);
  MPI_Comm_rank(comm, &rank);
  const int particles = m * m;
  const int first = particles * rank / size, last = particles * (rank + 1) / size;
  Mat A;
  MatCreateSBAIJ(comm, 3, 3 * (last - first), 3 * (last - first), PETSC_DETERMINE, PETSC_DETERMINE, 9, nullptr, 9,
                 nullptr, &A);
  MatSetOption(A, MAT_NEW_NONZERO_ALLOCATION_ERR, PETSC_FALSE);
  auto add_block = [&](PetscInt p, PetscInt q, const double* k, double sign) {
    double v[9];
    for (int e = 0; e < 9; ++e) v[e] = sign * k[e];
    MatSetValuesBlocked(A, 1, &p, 1, &q, v, ADD_VALUES);
  };
  // The coupling K of the bond between particles lo < hi.
  auto bond = [](PetscInt lo, PetscInt hi) {
    const double s = 1.0 + 0.5 * std::sin(0.7 * lo + 0.3 * hi), c = 0.2 * std::cos(0.1 * lo);
    return std::array<double, 9>{10 * s, c, 0, c, 3 * s, 0.1, 0, 0.1, s};
  };
  for (PetscInt p = first; p < last; ++p) {
    const double own = p == odd ? odd_drag : drag;
    const double d[9] = {own, 0, 0, 0, 2 * own, 0, 0, 0, 0.5 * own};
    add_block(p, p, d, 1);
    const int x = p % m, y = p / m;
    for (const auto& [dx, dy] : {std::pair{1, 0}, {0, 1}, {1, 1}, {-1, 0}, {0, -1}, {-1, -1}}) {
      if ((dx != 0 && dy != 0 && !diagonals) || x + dx < 0 || x + dx >= m || y + dy < 0 || y + dy >= m) continue;
      const PetscInt q = p + dx + m * dy;
      const auto k = bond(std::min(p, q), std::max(p, q));
      add_block(p, p, k.data(), 1);                // each particle adds its own diagonal block;
      if (q > p) add_block(p, q, k.data(), -1);  // the upper triangle holds the coupling
    }
  }
  MatAssemblyBegin(A, MAT_FINAL_ASSEMBLY);
  MatAssemblyEnd(A, MAT_FINAL_ASSEMBLY);
  return A;
}

// b_i = sin(phase + 0.37 i) + 0.1 by global index i.
inline void fill(Vec b, double phase) {
  PetscInt first, last;
  VecGetOwnershipRange(b, &first, &last);
  for (PetscInt i = first; i < last; ++i) VecSetValue(b, i, std::sin(phase + 0.37 * i) + 0.1, INSERT_VALUES);
  VecAssemblyBegin(b);
  VecAssemblyEnd(b);
}

// |b − A x| / |b|.
inline double relative_residual(Mat A, Vec b, Vec x) {
  Vec r;
  VecDuplicate(b, &r);
  MatMult(A, x, r);
  VecAYPX(r, -1.0, b);
  PetscReal rn, bn;
  VecNorm(r, NORM_2, &rn);
  VecNorm(b, NORM_2, &bn);
  VecDestroy(&r);
  return rn / bn;
}

// A chain of 4 particles per rank along the ranks, lubricated pairs between neighbours, with
// drag `drag`; besides, the first `cross` particles of each rank but the first pair with the
// last particle of the rank below, so that the separator of the subdomain Cholesky is
// (ranks − 1)·cross particles. Local indices: own particles 0–3, then the ghosts. The pair
// blocks scale with `scale`; new_pattern false keeps the last assembly's pattern.
inline void assemble_chain(thicken::PetscResistanceSolver& solver, double drag, int cross = 1, double scale = 1,
                           bool new_pattern = true) {
  using namespace thicken;
  const int size = world_size(), rank = world_rank(), n = 4;
  std::vector<std::int64_t> rows;
  for (int k = 0; k < n; ++k) rows.push_back(n * rank + k);
  std::vector<PairIndex> pattern;
  for (int k = 0; k + 1 < n; ++k) pattern.emplace_back(k, k + 1);
  if (rank > 0) {
    rows.push_back(n * rank - 1);
    for (int k = 0; k < cross; ++k) pattern.emplace_back(k, static_cast<int>(rows.size()) - 1);
  }
  if (rank + 1 < size)
    for (int k = 0; k < cross; ++k) {
      rows.push_back(n * rank + n + k);
      pattern.emplace_back(n - 1, static_cast<int>(rows.size()) - 1);
    }
  solver.begin_assembly(n, rows, pattern, new_pattern);
  for (int k = 0; k < n; ++k) solver.add_self(k, drag * drag_translation(1.0), drag * drag_rotation(1.0));
  for (std::size_t p = 0; p < pattern.size(); ++p) {
    auto [i, j] = pattern[p];
    // The lower global particle first, so that both ranks holding a pair add the same block.
    if (rows[i] > rows[j]) std::swap(i, j);
    const double g = static_cast<double>(rows[i]) + 0.1 * static_cast<double>(rows[j]);
    const double h = 0.02 * (1.0 + 0.5 * std::sin(0.9 * g));
    const Vec2 nrm(std::cos(0.4 * g), std::sin(0.4 * g));
    solver.add_pair(static_cast<int>(p), i, j, scale * lubrication_pair(1.0, 1.0, nrm, h, LubricationParams{}).R_FU);
  }
  solver.end_assembly();
}

// |b − R x| / |b| over all ranks for the chain, R the solver's last assembled matrix.
inline double chain_residual(thicken::PetscResistanceSolver& solver, const std::vector<double>& b,
                             const std::vector<double>& x) {
  std::vector<double> Rx;
  solver.multiply(x, Rx);
  double r = 0, bn = 0;
  for (std::size_t k = 0; k < b.size(); ++k) r += (Rx[k] - b[k]) * (Rx[k] - b[k]), bn += b[k] * b[k];
  MPI_Allreduce(MPI_IN_PLACE, &r, 1, MPI_DOUBLE, MPI_SUM, PETSC_COMM_WORLD);
  MPI_Allreduce(MPI_IN_PLACE, &bn, 1, MPI_DOUBLE, MPI_SUM, PETSC_COMM_WORLD);
  return std::sqrt(r / bn);
}

// Constructing a resistance solver with `option value` set throws a SolveError whose text
// holds `says` (the option is cleared again).
inline void expect_solver_refuses(const char* option, const char* value, const std::string& says) {
  PetscOptionsSetValue(nullptr, option, value);
  try {
    thicken::PetscResistanceSolver solver(PETSC_COMM_WORLD, 0);
    ADD_FAILURE() << option << " " << value << " was accepted";
  } catch (const thicken::SolveError& e) {
    EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
  }
  PetscOptionsClearValue(nullptr, option);
}

}  // namespace thicken_test
