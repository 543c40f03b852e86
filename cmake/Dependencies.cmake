# Finds the stack by its usual means; each failure names the Debian package and the
# cluster alternative (module load ... and CMAKE_PREFIX_PATH / PKG_CONFIG_PATH).
function(thicken_missing what debian)
  message(FATAL_ERROR
    "thicken: ${what} not found.\n"
    "  Debian/Ubuntu: apt-get install ${debian}   (or run scripts/setup)\n"
    "  Cluster: load the module (e.g. 'module load ${what}') and make sure it is on "
    "CMAKE_PREFIX_PATH or PKG_CONFIG_PATH.")
endfunction()

find_package(MPI COMPONENTS C CXX)
if(NOT MPI_FOUND)
  thicken_missing("MPI (Open MPI)" "libopenmpi-dev openmpi-bin")
endif()

find_package(PkgConfig)
if(NOT PkgConfig_FOUND)
  thicken_missing("pkg-config" "pkg-config")
endif()
# Debian installs PETSc's .pc under its own prefix; PETSC_DIR (cluster modules) wins.
if(DEFINED ENV{PETSC_DIR})
  list(APPEND CMAKE_PREFIX_PATH "$ENV{PETSC_DIR}" "$ENV{PETSC_DIR}/$ENV{PETSC_ARCH}")
endif()
pkg_check_modules(PETSc IMPORTED_TARGET PETSc>=3.18)
if(NOT PETSc_FOUND)
  thicken_missing("PETSc" "petsc-dev")
endif()

set(HDF5_PREFER_PARALLEL TRUE)
find_package(HDF5 COMPONENTS C)
if(NOT HDF5_FOUND)
  thicken_missing("HDF5 (parallel)" "libhdf5-openmpi-dev")
endif()
if(NOT HDF5_IS_PARALLEL)
  message(FATAL_ERROR "thicken: HDF5 was found at ${HDF5_INCLUDE_DIRS} but is not built with MPI. "
    "Install libhdf5-openmpi-dev or load a parallel HDF5 module.")
endif()
add_library(thicken::hdf5 INTERFACE IMPORTED)
target_include_directories(thicken::hdf5 INTERFACE ${HDF5_INCLUDE_DIRS})
target_link_libraries(thicken::hdf5 INTERFACE ${HDF5_LIBRARIES})
target_compile_definitions(thicken::hdf5 INTERFACE ${HDF5_DEFINITIONS})

# libyaml: campaign files (thicken campaign). PETSc's own YAML support does not export it.
pkg_check_modules(YAML IMPORTED_TARGET yaml-0.1)
if(NOT YAML_FOUND)
  thicken_missing("libyaml (yaml-0.1)" "libyaml-dev")
endif()

find_path(METIS_INCLUDE_DIR metis.h PATH_SUFFIXES metis)
find_library(METIS_LIBRARY metis)
if(NOT METIS_INCLUDE_DIR OR NOT METIS_LIBRARY)
  thicken_missing("METIS" "libmetis-dev")
endif()
add_library(thicken::metis INTERFACE IMPORTED)
target_include_directories(thicken::metis INTERFACE ${METIS_INCLUDE_DIR})
target_link_libraries(thicken::metis INTERFACE ${METIS_LIBRARY})

find_package(Eigen3 3.3 NO_MODULE)
if(NOT Eigen3_FOUND)
  thicken_missing("Eigen3" "libeigen3-dev")
endif()

# LAPACK for the dense separator of the subdomain Cholesky (src/solver/subdomain_cholesky.cpp);
# the one PETSc links (Debian: liblapack-dev, a petsc-dev dependency; the alternatives system
# picks OpenBLAS's where installed).
find_package(LAPACK)
if(NOT LAPACK_FOUND)
  thicken_missing("LAPACK" "liblapack-dev")
endif()

if(THICKEN_TESTS)
  find_package(GTest)
  if(NOT GTest_FOUND)
    thicken_missing("GoogleTest" "libgtest-dev")
  endif()
endif()

# MUMPS's own C interface, to factorise across ranks in thicken's ordering (src/solver/
# mumps_cholesky.cpp). Optional: without it MUMPS is reached through PETSc's interface only.
# Debian: libmumps-dev (petsc-dev depends on it); cluster: the MUMPS that PETSc was built with
# (PETSC_DIR/PETSC_ARCH, on CMAKE_PREFIX_PATH above).
find_path(MUMPS_INCLUDE_DIR dmumps_c.h)
find_library(DMUMPS_LIBRARY dmumps)
find_library(MUMPS_COMMON_LIBRARY mumps_common)
add_library(thicken::mumps INTERFACE IMPORTED)
if(MUMPS_INCLUDE_DIR AND DMUMPS_LIBRARY AND MUMPS_COMMON_LIBRARY)
  target_include_directories(thicken::mumps INTERFACE ${MUMPS_INCLUDE_DIR})
  target_link_libraries(thicken::mumps INTERFACE ${DMUMPS_LIBRARY} ${MUMPS_COMMON_LIBRARY})
  target_compile_definitions(thicken::mumps INTERFACE THICKEN_HAVE_MUMPS)
else()
  message(STATUS "thicken: MUMPS's C interface (dmumps_c.h, libdmumps) not found: across ranks "
    "MUMPS is used through PETSc, in its own ordering (apt-get install libmumps-dev)")
endif()
