# solver: the resistance problem R_FU Ṽ = b: the interface, the dense reference, PETSc with
# thicken's own factorisations as the registered PC "thicken". Needs only core below it.
#
# Public headers: include/solver/thicken/ (resistance_solver.hpp, petsc_solver.hpp); the
# internal ones (the factorisations, the PC, the lag policy, the PETSc checks) are private, in
# src/solver/.
add_library(thicken_solver STATIC
  block_cholesky.cpp
  cross_rank_product.cpp
  dense_cholesky.cpp
  dense_solver.cpp
  lag_policy.cpp
  lockstep_cg.cpp
  mumps_cholesky.cpp
  ordering.cpp
  petsc_check.cpp
  petsc_solver.cpp
  separator_tree.cpp
  subdomain_cholesky.cpp
  thicken_pc.cpp)
target_include_directories(thicken_solver
  PUBLIC ${PROJECT_SOURCE_DIR}/include/solver
  PRIVATE ${PROJECT_SOURCE_DIR}/src/solver)
target_link_libraries(thicken_solver
  PUBLIC thicken_core MPI::MPI_CXX PkgConfig::PETSc
  PRIVATE thicken::metis thicken::mumps LAPACK::LAPACK)
