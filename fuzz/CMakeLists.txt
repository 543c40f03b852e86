# libFuzzer targets (THICKEN_FUZZ=ON, clang): fuzz/fuzz_<reader>.cpp → fuzz_<reader>, run by
# scripts/fuzz with the seed corpus fuzz/corpus/<reader>/. Not part of the test suite.
file(GLOB FUZZ_TARGETS CONFIGURE_DEPENDS fuzz_*.cpp)
foreach(src ${FUZZ_TARGETS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE thicken_io)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endforeach()
