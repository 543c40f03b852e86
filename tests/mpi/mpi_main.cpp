// GoogleTest main for tests that use PETSc/MPI: initialises PETSc once, lets only rank 0
// print, and fails the run on any rank's failure.
#include <gtest/gtest.h>
#include <petscsys.h>

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  PetscInitialize(&argc, &argv, nullptr, nullptr);
  // The identities these tests check (force balance, power, dense = sparse, one rank = many)
  // hold to the solver's tolerance: solve to 10⁻¹² rather than the run default 10⁻⁷, so that
  // their bounds test round-off. Runs of the thicken executable keep the defaults.
  PetscBool given = PETSC_FALSE;
  PetscOptionsHasName(nullptr, nullptr, "-ksp_rtol", &given);
  if (!given) PetscOptionsSetValue(nullptr, "-ksp_rtol", "1e-12");
  int rank = 0;
  MPI_Comm_rank(PETSC_COMM_WORLD, &rank);
  if (rank != 0) {
    auto& listeners = ::testing::UnitTest::GetInstance()->listeners();
    delete listeners.Release(listeners.default_result_printer());
  }
  int failed = RUN_ALL_TESTS();
  int any = 0;
  MPI_Allreduce(&failed, &any, 1, MPI_INT, MPI_MAX, PETSC_COMM_WORLD);
  PetscFinalize();
  return any;
}
