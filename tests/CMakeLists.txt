include(GoogleTest)

# Unit tests of the pure units: one executable per file tests/unit/test_<module>.cpp, linked to
# the layer whose include root holds <module>.hpp, or to the one named here.
set(THICKEN_UNIT_LAYER_test_stability_limit integrate)  # StabilityLimit, dynamics.hpp
file(GLOB UNIT_TESTS CONFIGURE_DEPENDS unit/test_*.cpp)
foreach(src ${UNIT_TESTS})
  get_filename_component(name ${src} NAME_WE)
  set(layer ${THICKEN_UNIT_LAYER_${name}})
  if(NOT layer)
    string(REGEX REPLACE "^test_" "" module ${name})
    file(GLOB header ${PROJECT_SOURCE_DIR}/include/*/thicken/${module}.hpp)
    if(NOT header)
      message(FATAL_ERROR "tests/unit/${name}.cpp: no include/<layer>/thicken/${module}.hpp; "
                          "name its layer in THICKEN_UNIT_LAYER_${name}")
    endif()
    get_filename_component(dir ${header} DIRECTORY)
    get_filename_component(dir ${dir} DIRECTORY)
    get_filename_component(layer ${dir} NAME)
  endif()
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE thicken_${layer} GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
endforeach()

# The layer order (docs/architecture.md, "Layers"). In the build: a source of a layer that
# includes a header of a later layer does not compile, as its include root is not on the path
# (each probe compiles one such include against the layer's library and must fail for it).
foreach(probe core:params core:block_cholesky physics:pair_list domain:petsc_solver solver:dynamics
              integrate:analysis analysis:options)
  string(REPLACE ":" ";" probe ${probe})
  list(GET probe 0 layer)
  list(GET probe 1 header)
  set(probe layer_probe_${layer}_${header})
  set(src ${CMAKE_CURRENT_BINARY_DIR}/${probe}.cpp)
  file(CONFIGURE OUTPUT ${src} CONTENT "#include \"thicken/${header}.hpp\"\n")
  add_library(${probe} OBJECT EXCLUDE_FROM_ALL ${src})
  target_link_libraries(${probe} PRIVATE thicken_${layer})
  add_test(NAME ${probe} COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target ${probe})
  set_tests_properties(${probe} PROPERTIES LABELS "unit" RESOURCE_LOCK thicken_build TIMEOUT 120
                       PASS_REGULAR_EXPRESSION "thicken/${header}\\.hpp[^\n]*(No such file|not found)")
endforeach()
# And in the sources: every include and every layer's link line against the order.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME check_layers COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/check-layers)
  set_tests_properties(check_layers PROPERTIES LABELS "unit" TIMEOUT 60)
  # The scaling model of docs/performance.md (scripts/scaling-model; standard library only).
  add_test(NAME test_scaling_model
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/regression/test_scaling_model.py)
  set_tests_properties(test_scaling_model PROPERTIES LABELS "unit" TIMEOUT 60)
endif()

# Tests that need PETSc/MPI/HDF5 (tests/mpi/test_<x>.cpp) run under mpiexec -n 1, 2 and 4.
set(THICKEN_MPIEXEC ${MPIEXEC_EXECUTABLE} --oversubscribe --allow-run-as-root)
file(GLOB MPI_TESTS CONFIGURE_DEPENDS mpi/test_*.cpp)
foreach(src ${MPI_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src} mpi/mpi_main.cpp)
  target_link_libraries(${name} PRIVATE thicken_io GTest::gtest)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/src)  # the solver's private headers
  foreach(np 1 2 4)
    add_test(NAME ${name}_np${np}
             COMMAND ${THICKEN_MPIEXEC} -n ${np} $<TARGET_FILE:${name}>)
    set_tests_properties(${name}_np${np} PROPERTIES LABELS "mpi" PROCESSORS ${np}
                         ENVIRONMENT "OMPI_MCA_rmaps_base_oversubscribe=1")
  endforeach()
endforeach()

# LD_PRELOAD library making writes to chosen files fail with ENOSPC (support/enospc_shim.c),
# for the full-disk tests in test_faults. Not sanitized: it is preloaded into thicken.
add_library(thicken_enospc_shim MODULE support/enospc_shim.c)
target_compile_options(thicken_enospc_shim PRIVATE -fno-sanitize=all)
target_link_options(thicken_enospc_shim PRIVATE -fno-sanitize=all)
target_link_libraries(thicken_enospc_shim PRIVATE ${CMAKE_DL_LIBS})

# Serial integration tests (tests/regression/test_<x>.cpp): PETSc/HDF5 on one rank.
file(GLOB REGRESSION_TESTS CONFIGURE_DEPENDS regression/test_*.cpp)
foreach(src ${REGRESSION_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src} mpi/mpi_main.cpp)
  target_link_libraries(${name} PRIVATE thicken_io GTest::gtest)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/src)  # the solver's private headers
  target_compile_definitions(${name} PRIVATE THICKEN_ENOSPC_SHIM="$<TARGET_FILE:thicken_enospc_shim>")
  add_dependencies(${name} thicken_enospc_shim)
  add_test(NAME ${name} COMMAND $<TARGET_FILE:${name}>)
  set_tests_properties(${name} PROPERTIES LABELS "regression" TIMEOUT 600)
endforeach()
# The observers of the run loop (src/run).
target_link_libraries(test_run_observers PRIVATE thicken_run)

# Figures of one analysed run (share/plotting/plot_run.py, docs/analysis.md "Figures"): the
# test needs a Python with numpy, h5py and matplotlib, by preference Debian's
# /usr/bin/python3 (another python3 first on PATH may lack them). -DTHICKEN_PLOT_PYTHON=...
# names one; without a suitable interpreter the test is not registered.
set(THICKEN_PLOT_PYTHON "" CACHE FILEPATH "Python with numpy, h5py, matplotlib for test_plot")
set(_thicken_plot_candidates ${THICKEN_PLOT_PYTHON})
if(NOT THICKEN_PLOT_PYTHON)
  find_program(_thicken_path_python3 NAMES python3)
  set(_thicken_plot_candidates /usr/bin/python3 ${_thicken_path_python3})
endif()
set(_thicken_plot_python "")
foreach(py IN LISTS _thicken_plot_candidates)
  if(py AND EXISTS "${py}")
    execute_process(COMMAND "${py}" -c "import numpy, h5py, matplotlib"
                    RESULT_VARIABLE _rc OUTPUT_QUIET ERROR_QUIET TIMEOUT 60)
    if(_rc EQUAL 0)
      set(_thicken_plot_python "${py}")
      break()
    endif()
  endif()
endforeach()
if(_thicken_plot_python)
  message(STATUS "test_plot: figures tested with ${_thicken_plot_python}")
  # A Python test of tests/regression/<name>.py against the built binary's directory.
  function(thicken_python_test name)
    add_test(NAME ${name}
             COMMAND "${_thicken_plot_python}" ${CMAKE_CURRENT_SOURCE_DIR}/regression/${name}.py
                     $<TARGET_FILE_DIR:thicken>)
    set_tests_properties(${name} PROPERTIES LABELS "regression" TIMEOUT 300
                         ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;MPLBACKEND=Agg")
  endfunction()
  thicken_python_test(test_plot)
  # thicken sweep + thicken plot on synthetic run files (share/plotting/plot_sweep.py).
  thicken_python_test(test_plot_sweep)
  # The Python reader of run files (share/python/thicken_reader.py) on files of the built binary.
  thicken_python_test(test_reader)
  # What ParaView (the XDMF sidecar, read by paraview.simple) and OVITO (thicken export: extended
  # XYZ, LAMMPS dump and bonds, parsed from their documented grammars) read; skipped (77)
  # without ParaView's Python module.
  thicken_python_test(test_export)
  set_tests_properties(test_export PROPERTIES SKIP_RETURN_CODE 77)
  # Resubmission by jobscripts/run.slurm and sweep.slurm, with stand-in sbatch and scontrol.
  add_test(NAME test_jobscripts
           COMMAND "${_thicken_plot_python}" ${CMAKE_CURRENT_SOURCE_DIR}/regression/test_jobscripts.py)
  set_tests_properties(test_jobscripts PROPERTIES LABELS "regression" TIMEOUT 120)
  # A short soak (scripts/soak, docs/reliability.md): SIGKILLs at random moments and during
  # checkpoint writes, restarts, the result compared bit for bit (the same Python: h5py, numpy).
  add_test(NAME test_soak
           COMMAND "${_thicken_plot_python}" ${PROJECT_SOURCE_DIR}/scripts/soak --kills 5 --N 64
                   --strain 0.03 --seed 1 --thicken $<TARGET_FILE:thicken>)
  set_tests_properties(test_soak PROPERTIES LABELS "regression" TIMEOUT 60)
else()
  message(STATUS "test_plot: not registered (no Python importing numpy, h5py and matplotlib; "
                 "apt-get install python3-h5py python3-matplotlib, or -DTHICKEN_PLOT_PYTHON=...)")
endif()
