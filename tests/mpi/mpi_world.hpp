// PETSC_COMM_WORLD's size and this process's rank, for the tests under mpiexec.
#pragma once
#include <petscsys.h>

namespace thicken_test {

inline int world_size() {
  int n = 1;
  MPI_Comm_size(PETSC_COMM_WORLD, &n);
  return n;
}

inline int world_rank() {
  int r = 0;
  MPI_Comm_rank(PETSC_COMM_WORLD, &r);
  return r;
}

inline bool root() { return world_rank() == 0; }

}  // namespace thicken_test
