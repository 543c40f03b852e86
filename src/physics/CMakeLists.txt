# physics: the pair terms as pure functions of geometry and motion (no pair list), and the
# run parameters built from their parameter structs. Eigen only (through core).
add_library(thicken_physics STATIC
  contact.cpp
  drag.cpp
  lubrication.cpp
  params.cpp
  repulsion.cpp
  texture.cpp)
target_include_directories(thicken_physics PUBLIC ${PROJECT_SOURCE_DIR}/include/physics)
target_link_libraries(thicken_physics PUBLIC thicken_core)
