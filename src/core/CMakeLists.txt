# core: units and small vectors, the Lees–Edwards box, particle arrays, the cell-list pair
# search, the stage clocks, signal holding, OptionError. Eigen only.
add_library(thicken_core STATIC
  box.cpp
  pairs.cpp
  stages.cpp)
target_include_directories(thicken_core PUBLIC ${PROJECT_SOURCE_DIR}/include/core)
target_link_libraries(thicken_core PUBLIC Eigen3::Eigen)
