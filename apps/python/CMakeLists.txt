# The Python package `macrocal` (pybind11 over the same library as the
# command line): the extension module macrocal_native and the package's .py
# files, put together in ${CMAKE_BINARY_DIR}/python/macrocal so that
# `PYTHONPATH=build/release/python /usr/bin/python3 -c "import macrocal"`
# works from the build tree. Debian's /usr/bin/python3 is the interpreter:
# its python3-numpy and python3-pandas are what the package needs (a pyenv
# python3 earlier on PATH has neither).
include(GNUInstallDirs)

if(EXISTS /usr/bin/python3 AND NOT DEFINED Python_EXECUTABLE)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
if(EXISTS /usr/bin/python3 AND NOT DEFINED Python3_EXECUTABLE)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
# pybind11 finds the interpreter with CMake's FindPython (Python_EXECUTABLE).
set(PYBIND11_FINDPYTHON ON)
find_package(Python COMPONENTS Interpreter Development.Module REQUIRED)
find_package(pybind11 2.6 CONFIG REQUIRED)
set(MACROCAL_PYTHON_EXECUTABLE ${Python_EXECUTABLE} CACHE INTERNAL
    "The interpreter the Python package is built for and tested with")

set(MACROCAL_PYTHON_PACKAGE_DIR ${CMAKE_BINARY_DIR}/python/macrocal)

# NO_EXTRAS: no link-time optimisation and no stripping (the static
# libraries it links are not LTO objects; a plain link is faster).
pybind11_add_module(macrocal_native MODULE NO_EXTRAS bindings/macrocal_native.cc)
target_compile_options(macrocal_native PRIVATE ${MACROCAL_WARNINGS})
target_compile_definitions(macrocal_native PRIVATE MACROCAL_VERSION="${PROJECT_VERSION}")
target_link_libraries(macrocal_native PRIVATE macrocal::plugins)
set_target_properties(macrocal_native PROPERTIES
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON
  LIBRARY_OUTPUT_DIRECTORY ${MACROCAL_PYTHON_PACKAGE_DIR})

# The package's Python files, copied beside the module when they change.
file(GLOB MACROCAL_PYTHON_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/macrocal/*.py)
set(MACROCAL_PYTHON_COPIES)
foreach(source ${MACROCAL_PYTHON_SOURCES})
  get_filename_component(name ${source} NAME)
  set(copy ${MACROCAL_PYTHON_PACKAGE_DIR}/${name})
  add_custom_command(OUTPUT ${copy}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${source} ${copy}
    DEPENDS ${source}
    COMMENT "Copying macrocal/${name} into the build's Python package")
  list(APPEND MACROCAL_PYTHON_COPIES ${copy})
endforeach()
add_custom_target(macrocal_python ALL DEPENDS ${MACROCAL_PYTHON_COPIES} macrocal_native)

# Where cmake --install puts the package: lib/python3.X/dist-packages under
# the prefix, which Debian's interpreter searches for /usr/local (the
# default prefix); for another prefix, PYTHONPATH=<prefix>/lib/python3.X/dist-packages.
set(MACROCAL_PYTHON_INSTALL_DIR
    lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages/macrocal CACHE STRING
    "Where cmake --install puts the Python package (relative: under the prefix)")
# The installed module finds the installed shared libraries relative to itself.
file(RELATIVE_PATH MACROCAL_PYTHON_TO_LIBDIR /prefix/${MACROCAL_PYTHON_INSTALL_DIR}
     /prefix/${CMAKE_INSTALL_LIBDIR})
set_target_properties(macrocal_native PROPERTIES INSTALL_RPATH "$ORIGIN/${MACROCAL_PYTHON_TO_LIBDIR}")
install(TARGETS macrocal_native LIBRARY DESTINATION ${MACROCAL_PYTHON_INSTALL_DIR})
install(FILES ${MACROCAL_PYTHON_SOURCES} DESTINATION ${MACROCAL_PYTHON_INSTALL_DIR})
# `macrocal report` runs the package: it looks for it at this path relative
# to the program's folder (and in the build tree).
file(RELATIVE_PATH MACROCAL_BIN_TO_PYTHON /prefix/${CMAKE_INSTALL_BINDIR}
     /prefix/${MACROCAL_PYTHON_INSTALL_DIR}/..)
target_compile_definitions(macrocal_cli PRIVATE MACROCAL_PYTHON_FROM_BIN="${MACROCAL_BIN_TO_PYTHON}")
