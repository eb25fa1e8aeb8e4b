find_package(GTest REQUIRED)
include(GoogleTest)

# Real measured data lives beside the checkout (../shared/data); tests that need
# it skip with a message when it is absent.
get_filename_component(MACROCAL_SHARED_DATA_DEFAULT "${PROJECT_SOURCE_DIR}/../shared/data" ABSOLUTE)
set(MACROCAL_SHARED_DATA "${MACROCAL_SHARED_DATA_DEFAULT}" CACHE PATH
    "Folder of the real measured data sets (tests skip when absent)")

# One test executable per source directory under tests/, mirroring the tree.
function(macrocal_add_test_dir dir)
  file(GLOB sources CONFIGURE_DEPENDS ${dir}/*_test.cc)
  if(NOT sources)
    return()
  endif()
  string(REPLACE "/" "_" name "${dir}")
  add_executable(${name}_tests ${sources})
  target_compile_options(${name}_tests PRIVATE ${MACROCAL_WARNINGS})
  target_link_libraries(${name}_tests PRIVATE macrocal::plugins GTest::gtest GTest::gtest_main GTest::gmock)
  target_compile_definitions(${name}_tests PRIVATE
    MACROCAL_SHARED_DATA="${MACROCAL_SHARED_DATA}"
    MACROCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    MACROCAL_CLI="$<TARGET_FILE:macrocal>")
  add_dependencies(${name}_tests macrocal)
  # Tests named *Slow* or *MonteCarlo* are labelled slow and excluded by default.
  gtest_discover_tests(${name}_tests DISCOVERY_TIMEOUT 60
    PROPERTIES LABELS "${name}")
endfunction()

macrocal_add_test_dir(core)
macrocal_add_test_dir(plugins/ranging)
macrocal_add_test_dir(apps)

if(MACROCAL_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
