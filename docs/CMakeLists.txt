# The API reference (docs/api.md): Doxygen over the public headers, built
# by the target `doc` when Doxygen is found. The test `doc_api` (label
# "doc") builds it and fails on any Doxygen warning.
find_package(Doxygen)
if(NOT DOXYGEN_FOUND)
  message(STATUS "Doxygen not found: no target doc (apt-get install doxygen)")
  return()
endif()
# The comment filter needs only Python's standard library; Debian's first.
find_program(MACROCAL_DOC_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
find_program(MACROCAL_DOC_PYTHON NAMES python3 REQUIRED)

set(MACROCAL_DOC_OUTPUT "${CMAKE_CURRENT_BINARY_DIR}/api")
file(GLOB plugin_headers CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/plugins/*/*.h")
list(SORT plugin_headers)
list(JOIN plugin_headers " \\\n                         " MACROCAL_DOC_PLUGIN_HEADERS)
configure_file(api/Doxyfile.in "${CMAKE_CURRENT_BINARY_DIR}/Doxyfile" @ONLY)

# `macrocal_doc` always; `doc` too when macrocal is the top-level project
# (as a subproject it leaves the name `doc` to its parent).
add_custom_target(macrocal_doc
  COMMAND ${CMAKE_COMMAND} -E make_directory "${MACROCAL_DOC_OUTPUT}"
  COMMAND ${DOXYGEN_EXECUTABLE} "${CMAKE_CURRENT_BINARY_DIR}/Doxyfile"
  WORKING_DIRECTORY "${PROJECT_SOURCE_DIR}"
  COMMENT "API reference: ${MACROCAL_DOC_OUTPUT}/html/index.html"
  VERBATIM)
if(PROJECT_IS_TOP_LEVEL)
  add_custom_target(doc)
  add_dependencies(doc macrocal_doc)
endif()

if(MACROCAL_BUILD_TESTS)
  # The same configuration into a directory of its own, so that the test
  # never races the target doc. WARN_AS_ERROR = FAIL_ON_WARNINGS: any
  # warning fails it (they are printed).
  set(MACROCAL_DOC_OUTPUT "${CMAKE_CURRENT_BINARY_DIR}/api-test")
  configure_file(api/Doxyfile.in "${CMAKE_CURRENT_BINARY_DIR}/Doxyfile-test" @ONLY)
  add_test(NAME doc_api
    COMMAND ${DOXYGEN_EXECUTABLE} "${CMAKE_CURRENT_BINARY_DIR}/Doxyfile-test"
    WORKING_DIRECTORY "${PROJECT_SOURCE_DIR}")
  set_tests_properties(doc_api PROPERTIES LABELS "doc")
endif()
