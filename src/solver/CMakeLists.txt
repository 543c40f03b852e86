# solver: the resistance problem R_FU Ṽ = b: the interface, the dense reference, PETSc and
# thicken's own factorisations. Needs only core below it.
#
# Public headers: include/solver/thicken/ (resistance_solver.hpp, petsc_solver.hpp). The
# solver's internal headers still in include/thicken/ (block_cholesky.hpp, ...) are public
# too until they move to src/solver/, because petsc_solver.hpp includes lockstep_cg.hpp.
add_library(thicken_solver STATIC
  block_cholesky.cpp
  cross_rank_product.cpp
  dense_cholesky.cpp
  dense_solver.cpp
  lockstep_cg.cpp
  mumps_cholesky.cpp
  ordering.cpp
  petsc_solver.cpp
  subdomain_cholesky.cpp)
target_include_directories(thicken_solver
  PUBLIC ${PROJECT_SOURCE_DIR}/include/solver ${PROJECT_SOURCE_DIR}/include
  PRIVATE ${PROJECT_SOURCE_DIR}/src/solver)
target_link_libraries(thicken_solver
  PUBLIC thicken_core MPI::MPI_CXX PkgConfig::PETSc
  PRIVATE thicken::metis thicken::mumps LAPACK::LAPACK)
