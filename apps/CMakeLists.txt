# The command line: a library over a registry of plugins (tests link it with
# test-only plugins) and the `macrocal` program over the built-in ones.
file(GLOB MACROCAL_CLI_SOURCES CONFIGURE_DEPENDS macrocal/*.cc)
list(REMOVE_ITEM MACROCAL_CLI_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/macrocal/main.cc)
# Static: it is part of the program (and of the apps tests), not installed.
add_library(macrocal_cli STATIC ${MACROCAL_CLI_SOURCES})
add_library(macrocal::cli ALIAS macrocal_cli)
target_include_directories(macrocal_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/macrocal)
target_compile_options(macrocal_cli PRIVATE ${MACROCAL_WARNINGS})
target_compile_definitions(macrocal_cli PRIVATE MACROCAL_VERSION="${PROJECT_VERSION}")
target_link_libraries(macrocal_cli PUBLIC macrocal::core CLI11::CLI11)

add_executable(macrocal macrocal/main.cc)
target_compile_options(macrocal PRIVATE ${MACROCAL_WARNINGS})
target_link_libraries(macrocal PRIVATE macrocal::cli macrocal::plugins)
install(TARGETS macrocal)

# The Python package (apps/python): a front end like the command line.
# Not in the sanitizer and fuzz builds: an extension module cannot load an
# ASan runtime into an interpreter built without it.
option(MACROCAL_BUILD_PYTHON "Build the Python package (pybind11)" ON)
if(MACROCAL_BUILD_PYTHON AND NOT MACROCAL_SANITIZE AND NOT MACROCAL_FUZZ)
  add_subdirectory(python)
endif()
