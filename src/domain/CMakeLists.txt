# domain: the configuration (State), packings, the pair list with its contact history, and
# the decomposition across MPI ranks (METIS partitions).
add_library(thicken_domain STATIC
  domain.cpp
  packing.cpp
  pair_list.cpp
  spatial_domain.cpp)
target_include_directories(thicken_domain PUBLIC ${PROJECT_SOURCE_DIR}/include/domain)
target_link_libraries(thicken_domain PUBLIC thicken_physics MPI::MPI_CXX PRIVATE thicken::metis)
