# Small programs that use the library directly, one per model family.
#
# Inside macrocal's build they link the targets of the tree; built on their
# own, they are a project that finds an installed macrocal:
#
#   cmake -S examples/library -B build-examples -DCMAKE_PREFIX_PATH=/usr/local
#   cmake --build build-examples && build-examples/calibrate_tof_testbed
#
# (tests/CMakeLists.txt builds them that way against a test installation.)
cmake_minimum_required(VERSION 3.22)
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  project(macrocal_examples LANGUAGES CXX)
  set(CMAKE_CXX_STANDARD 20)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  find_package(macrocal 0.1 REQUIRED)
endif()

foreach(example calibrate_tof_testbed synchronise_clocks calibrate_temperature_array)
  add_executable(${example} ${example}.cc)
  target_compile_options(${example} PRIVATE ${MACROCAL_WARNINGS})
  target_link_libraries(${example} PRIVATE macrocal::macrocal)
endforeach()
