# analysis: statistics of one run and across runs, as pure functions of what io reads. Needs
# only core and physics (the box, pair search, textures).
add_library(thicken_analysis STATIC
  analysis.cpp
  friction.cpp
  pair_statistics.cpp
  rheology.cpp
  sweep.cpp
  velocities.cpp)
target_include_directories(thicken_analysis PUBLIC ${PROJECT_SOURCE_DIR}/include/analysis)
target_link_libraries(thicken_analysis PUBLIC thicken_physics)
