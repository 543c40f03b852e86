# integrate: the sums of the pair terms over the pair list and their assembly into the
# solver, one time step (stress control, the dt rule), per-step observables, jamming.
add_library(thicken_integrate STATIC
  dynamics.cpp
  interactions.cpp
  observables.cpp)
target_include_directories(thicken_integrate PUBLIC ${PROJECT_SOURCE_DIR}/include/integrate)
target_link_libraries(thicken_integrate PUBLIC thicken_domain thicken_solver)
