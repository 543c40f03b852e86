// A test matrix for the factorisations across ranks (MUMPS, subdomain Cholesky): an m × m
// lattice of particles with 3 unknowns each, in SBAIJ with 3×3 blocks, and helpers for its
// right-hand sides and residuals.
#pragma once
#include "mpi_world.hpp"
#include <petscmat.h>
#include <algorithm>
#include <array>
#include <cmath>
#include <utility>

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

}  // namespace thicken_test
