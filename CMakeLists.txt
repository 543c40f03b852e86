cmake_minimum_required(VERSION 3.18)
project(thicken VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(THICKEN_TESTS "Build the GoogleTest suites" ON)
option(THICKEN_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(THICKEN_FUZZ "Build the libFuzzer targets fuzz/fuzz_*.cpp (clang; see scripts/fuzz)" OFF)
# -O3 -march=native makes the assembly a third faster than -O2 for x86-64 (docs/performance.md);
# such a binary cannot run on an older CPU than the build machine's (drivers/cpu_check.cpp
# then stops it at start-up, naming what is missing).
option(THICKEN_NATIVE "Optimise for the build machine's CPU (-march=native)" ON)

add_compile_options(-Wall -Wextra -Wpedantic)
set(THICKEN_BUILD "${CMAKE_BUILD_TYPE}")
if(THICKEN_NATIVE)
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag(-march=native THICKEN_HAVE_MARCH_NATIVE)
  if(THICKEN_HAVE_MARCH_NATIVE)
    add_compile_options(-march=native)
    string(APPEND THICKEN_BUILD ", -march=native")
    if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
      # GCC 12 gives false maybe-uninitialized warnings inside its own avx512fintrin.h when it
      # compiles Eigen for AVX-512 (hundreds per build, none in thicken's code).
      add_compile_options(-Wno-maybe-uninitialized)
    endif()
  else()
    message(STATUS "thicken: ${CMAKE_CXX_COMPILER_ID} does not take -march=native; building for its default target")
  endif()
endif()
if(THICKEN_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

if(THICKEN_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "THICKEN_FUZZ needs clang: CC=clang CXX=clang++ cmake -DTHICKEN_FUZZ=ON ...")
  endif()
  # Coverage for libFuzzer and AddressSanitizer in every library; the targets add the driver.
  add_compile_options(-fsanitize=fuzzer-no-link,address -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address)
endif()

include(cmake/Dependencies.cmake)

# One static library per layer, in this order; each links only layers before it (docs/
# architecture.md, "Layers"). A layer's public headers are in include/<layer>/thicken/, on the
# include path of that layer and of the layers that link it, so that an include of a later
# layer's header does not compile. scripts/check-layers checks the same order.
set(THICKEN_LAYERS core physics domain solver integrate analysis io run)
foreach(layer IN LISTS THICKEN_LAYERS)
  add_subdirectory(src/${layer})
endforeach()
# Every library layer, for whatever sits on top of io (the executable, tests, fuzz targets).
add_library(thicken_lib INTERFACE)
target_link_libraries(thicken_lib INTERFACE thicken_io)

add_executable(thicken
  drivers/analyze.cpp
  drivers/bench.cpp
  drivers/campaign.cpp
  drivers/common.cpp
  drivers/cpu_check.cpp
  drivers/export.cpp
  drivers/main.cpp
  drivers/plot.cpp
  drivers/run.cpp
  drivers/sweep.cpp)
if(THICKEN_HAVE_MARCH_NATIVE AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64")
  # The start-up check must not itself use what it checks for (the later -march wins).
  set_source_files_properties(drivers/cpu_check.cpp PROPERTIES COMPILE_OPTIONS "-march=x86-64;-mtune=generic")
endif()
target_link_libraries(thicken PRIVATE thicken_run)

# Kernel timings behind docs/performance.md ("Measurements behind the code"), built on request:
# cmake --build build --target bench_front_kernels.
add_executable(bench_front_kernels EXCLUDE_FROM_ALL benchmarks/front_kernels.cpp)
target_include_directories(bench_front_kernels PRIVATE ${PROJECT_SOURCE_DIR}/src/solver)
target_link_libraries(bench_front_kernels PRIVATE thicken_solver LAPACK::LAPACK)

# `cmake --install build --prefix P`: the executable in P/bin; the campaign files, example
# inputs, plotting scripts, Python reader and SLURM job scripts in P/share/thicken; the
# documentation in P/share/doc/thicken. An installed binary still looks for the plotting
# scripts in the source tree unless THICKEN_PLOTTING_DIR names P/share/thicken/plotting.
include(GNUInstallDirs)
install(TARGETS thicken RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY share/campaigns share/examples share/plotting share/python
        DESTINATION ${CMAKE_INSTALL_DATADIR}/thicken USE_SOURCE_PERMISSIONS)
install(DIRECTORY jobscripts DESTINATION ${CMAKE_INSTALL_DATADIR}/thicken USE_SOURCE_PERMISSIONS)
install(DIRECTORY docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(FILES README.md CONTRIBUTING.md DESTINATION ${CMAKE_INSTALL_DOCDIR})

if(THICKEN_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(THICKEN_FUZZ)
  add_subdirectory(fuzz)
endif()
