include(GoogleTest)

# Unit tests of the pure units: one executable per file tests/unit/test_<module>.cpp.
file(GLOB UNIT_TESTS CONFIGURE_DEPENDS unit/test_*.cpp)
foreach(src ${UNIT_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE thicken_physics GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
endforeach()

# Tests that need PETSc/MPI/HDF5 (tests/mpi/test_<x>.cpp) run under mpiexec -n 1, 2 and 4.
set(THICKEN_MPIEXEC ${MPIEXEC_EXECUTABLE} --oversubscribe --allow-run-as-root)
file(GLOB MPI_TESTS CONFIGURE_DEPENDS mpi/test_*.cpp)
foreach(src ${MPI_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src} mpi/mpi_main.cpp)
  target_link_libraries(${name} PRIVATE thicken_lib GTest::gtest)
  foreach(np 1 2 4)
    add_test(NAME ${name}_np${np}
             COMMAND ${THICKEN_MPIEXEC} -n ${np} $<TARGET_FILE:${name}>)
    set_tests_properties(${name}_np${np} PROPERTIES LABELS "mpi" PROCESSORS ${np}
                         ENVIRONMENT "OMPI_MCA_rmaps_base_oversubscribe=1")
  endforeach()
endforeach()

# Serial integration tests (tests/regression/test_<x>.cpp): PETSc/HDF5 on one rank.
file(GLOB REGRESSION_TESTS CONFIGURE_DEPENDS regression/test_*.cpp)
foreach(src ${REGRESSION_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src} mpi/mpi_main.cpp)
  target_link_libraries(${name} PRIVATE thicken_lib GTest::gtest)
  add_test(NAME ${name} COMMAND $<TARGET_FILE:${name}>)
  set_tests_properties(${name} PROPERTIES LABELS "regression" TIMEOUT 600)
endforeach()
