# io: options, run files, XDMF, checkpoints, analysis and sweep output, the analysis of a run
# file across ranks, campaigns, locks, build information. Private headers: h5.hpp, text.hpp.
add_library(thicken_io STATIC
  analysis_io.cpp
  campaign.cpp
  checkpoint.cpp
  export.cpp
  h5.cpp
  help.cpp
  info.cpp
  invocation.cpp
  options.cpp
  parameter_table.cpp
  run_analysis.cpp
  run_lock.cpp
  runfile.cpp
  sweep_io.cpp
  xdmf.cpp)
target_include_directories(thicken_io PUBLIC ${PROJECT_SOURCE_DIR}/include/io)
target_link_libraries(thicken_io
  PUBLIC thicken_integrate thicken_analysis MPI::MPI_CXX PkgConfig::PETSc thicken::hdf5
  PRIVATE PkgConfig::YAML)
# The build information of `thicken info` and /parameters; the drivers and tests use them too.
target_compile_definitions(thicken_io PUBLIC THICKEN_VERSION="${PROJECT_VERSION}" THICKEN_BUILD="${THICKEN_BUILD}"
                           THICKEN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
