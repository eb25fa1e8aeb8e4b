find_package(GTest REQUIRED)
include(GoogleTest)

# Real measured data lives beside the checkout (../shared/data); tests that need
# it skip with a message when it is absent.
get_filename_component(MACROCAL_SHARED_DATA_DEFAULT "${PROJECT_SOURCE_DIR}/../shared/data" ABSOLUTE)
set(MACROCAL_SHARED_DATA "${MACROCAL_SHARED_DATA_DEFAULT}" CACHE PATH
    "Folder of the real measured data sets (tests skip when absent)")

# One test executable per source directory under tests/, mirroring the tree.
# Files named *_slow_test.cc (Monte Carlo, scale) go into a second executable
# labelled "slow"; apps/scripts/test.sh runs them only with --slow.
function(macrocal_add_test_exe name labels)
  add_executable(${name} ${ARGN})
  target_compile_options(${name} PRIVATE ${MACROCAL_WARNINGS})
  # The code under test keeps the build's optimisation; the tests' own code
  # is compiled at -O1 (core_tests: 1 min 36 s to build against 2 min 0 s
  # at -O3, and the same 7 s to run).
  if(CMAKE_BUILD_TYPE STREQUAL "Release")
    target_compile_options(${name} PRIVATE -O1)
  endif()
  if(MACROCAL_SANITIZE)
    # UBSan checks the code under test (the libraries and the CLI; inline
    # code from their headers that a test instantiates may keep the test's
    # uninstrumented copy); the tests themselves build without it, a third
    # less compile time. ASan
    # stays on everywhere: it defines __SANITIZE_ADDRESS__, which changes
    # inline code (Eigen's aligned allocation), so mixing would break the
    # one-definition rule.
    target_compile_options(${name} PRIVATE -fno-sanitize=undefined)
  endif()
  # Shared test helpers: #include "testing/...".
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  # Tests of core/ see only the core (and the test models in testing/): a
  # core test that reached for a plugin would not link.
  if(name MATCHES "^core_")
    set(under_test macrocal::core)
  else()
    set(under_test macrocal::plugins)
  endif()
  target_link_libraries(${name} PRIVATE ${under_test} GTest::gtest GTest::gtest_main GTest::gmock)
  target_compile_definitions(${name} PRIVATE
    MACROCAL_SHARED_DATA="${MACROCAL_SHARED_DATA}"
    MACROCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    MACROCAL_CLI="$<TARGET_FILE:macrocal>")
  add_dependencies(${name} macrocal)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${labels}")
endfunction()

function(macrocal_add_test_dir dir)
  file(GLOB sources CONFIGURE_DEPENDS ${dir}/*_test.cc)
  file(GLOB slow_sources CONFIGURE_DEPENDS ${dir}/*_slow_test.cc)
  if(slow_sources)
    list(REMOVE_ITEM sources ${slow_sources})
  endif()
  string(REPLACE "/" "_" name "${dir}")
  if(sources)
    macrocal_add_test_exe(${name}_tests "${name}" ${sources})
  endif()
  if(slow_sources)
    macrocal_add_test_exe(${name}_slow_tests "${name};slow" ${slow_sources})
  endif()
endfunction()

macrocal_add_test_dir(core)
macrocal_add_test_dir(plugins/ranging)
macrocal_add_test_dir(plugins/clock)
macrocal_add_test_dir(plugins/temperature)
macrocal_add_test_dir(apps)
# The fuzz harnesses' bodies, replayed over their corpora and crashes
# (fuzz/README.md); the libFuzzer targets themselves are fuzz/CMakeLists.txt.
macrocal_add_test_dir(fuzz)
file(GLOB fuzz_harnesses CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/*_fuzzer.cc)
target_sources(fuzz_tests PRIVATE ${fuzz_harnesses} fuzz/fuzz_support.cc)

# The regression corpus (regression/README.md): one test per case file,
# discovered when apps_tests is linked. The list of case names is a link
# dependency, so adding or removing a case file relinks and rediscovers.
file(GLOB regression_cases RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}/regression/cases
     CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/regression/cases/*)
list(JOIN regression_cases "\n" regression_case_list)
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/regression_cases.txt
     CONTENT "${regression_case_list}\n")
set_property(TARGET apps_tests APPEND PROPERTY LINK_DEPENDS
             ${CMAKE_CURRENT_BINARY_DIR}/regression_cases.txt)

# Ceres is the independent nonlinear least-squares solver the tof-full tests
# check the core's Gauss-Newton optimum against (the top level finds it).
target_link_libraries(plugins_ranging_tests PRIVATE macrocal_ceres)

if(MACROCAL_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()

# The command line as a library: apps tests register test-only plugins.
target_link_libraries(apps_tests PRIVATE macrocal::cli)

# examples/library: each program checks its own result against the
# simulation's truth (exit 1 otherwise); and the same programs built as a
# separate project against an installed macrocal (not under the sanitizers:
# that project is built without them).
if(MACROCAL_BUILD_EXAMPLES)
  foreach(example calibrate_tof_testbed synchronise_clocks calibrate_temperature_array)
    add_test(NAME examples.${example} COMMAND ${example})
    set_tests_properties(examples.${example} PROPERTIES LABELS examples)
  endforeach()
  if(NOT MACROCAL_SANITIZE AND NOT MACROCAL_FUZZ)
    add_test(NAME examples.install_consumer
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/examples/install_consumer_test.sh
                     ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR}
                     ${CMAKE_CURRENT_BINARY_DIR}/install_consumer)
    set_tests_properties(examples.install_consumer PROPERTIES LABELS examples TIMEOUT 600)
  endif()
endif()

# The documentation's links and paths (README.md, docs/, the READMEs): every
# relative link and repository path resolves, and no page names a path users
# do not have. Python's standard library only; Debian's python3 first.
find_program(MACROCAL_DOC_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
find_program(MACROCAL_DOC_PYTHON NAMES python3 REQUIRED)
add_test(NAME docs_links
  COMMAND ${MACROCAL_DOC_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/docs/links_test.py ${PROJECT_SOURCE_DIR})
set_tests_properties(docs_links PROPERTIES LABELS "doc")
# The reader of the headers' comments for the API reference (docs/api.md).
add_test(NAME docs_doxygen_filter
  COMMAND ${MACROCAL_DOC_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/docs/doxygen_filter_test.py ${PROJECT_SOURCE_DIR})
set_tests_properties(docs_doxygen_filter PROPERTIES LABELS "doc")

# The Python package (apps/python; not built under MACROCAL_SANITIZE): its
# pytest files run with Debian's interpreter, the build's package first on
# PYTHONPATH, and the CLI to compare against; the report's tests (headless
# Chromium among them) are a second ctest test, so the two run in parallel.
if(TARGET macrocal_native)
  file(GLOB python_package_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/apps/python/test_*.py)
  file(GLOB python_report_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/apps/python/test_report*.py)
  list(REMOVE_ITEM python_package_tests ${python_report_tests})
  foreach(suite package report)
    add_test(NAME python_${suite}_tests
      COMMAND ${MACROCAL_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider ${python_${suite}_tests}
      WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
    set_tests_properties(python_${suite}_tests PROPERTIES
      LABELS "apps;python"
      ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;MACROCAL_CLI=$<TARGET_FILE:macrocal>;MACROCAL_SOURCE_DIR=${PROJECT_SOURCE_DIR};PYTHONDONTWRITEBYTECODE=1")
  endforeach()
endif()
