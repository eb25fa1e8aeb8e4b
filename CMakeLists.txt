cmake_minimum_required(VERSION 3.22)
project(macrocal VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# Position-independent code throughout: with BUILD_SHARED_LIBS=OFF the
# Python extension module (apps/python) links the static libraries.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# As a subproject (add_subdirectory, FetchContent) macrocal builds only its
# libraries: the program, the tests, the benchmarks and the examples are on by
# default only when it is the top-level project.
option(MACROCAL_BUILD_CLI "Build the macrocal program (needs CLI11)" ${PROJECT_IS_TOP_LEVEL})
option(MACROCAL_BUILD_TESTS "Build the GoogleTest suite (needs the program)" ${PROJECT_IS_TOP_LEVEL})
option(MACROCAL_BUILD_BENCHMARKS "Build the Google Benchmark programs" ${PROJECT_IS_TOP_LEVEL})
option(MACROCAL_BUILD_EXAMPLES "Build the example programs of examples/library" ${PROJECT_IS_TOP_LEVEL})
# Shared libraries: an installed macrocal is found with find_package and
# needs none of its private dependencies' headers or CMake files (CHOLMOD,
# hypre, Ipopt, Ceres stay behind the library); the Python module links them.
option(BUILD_SHARED_LIBS "Build macrocal's libraries as shared libraries" ON)
if(MACROCAL_BUILD_TESTS AND NOT MACROCAL_BUILD_CLI)
  message(FATAL_ERROR "MACROCAL_BUILD_TESTS=ON needs MACROCAL_BUILD_CLI=ON (the tests run the program)")
endif()
option(MACROCAL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(MACROCAL_FUZZ "Build the libFuzzer harnesses of tests/fuzz (clang only)" OFF)

# Warnings are errors in all project code (third-party headers are SYSTEM).
set(MACROCAL_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion
    -Wno-sign-conversion -Werror)
# GCC 12 reports a false -Wrestrict inside std::string at -O3 (GCC bug 105329).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  list(APPEND MACROCAL_WARNINGS -Wno-restrict)
endif()
if(MACROCAL_SANITIZE)
  # -O1 -g1: fast to build, readable stacks, still catches what ASan/UBSan do.
  add_compile_options(-O1 -g1 -fsanitize=address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(MACROCAL_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "MACROCAL_FUZZ=ON needs clang (-DCMAKE_CXX_COMPILER=clang++)")
  endif()
  # Every library is instrumented for coverage and checked by ASan + UBSan;
  # only the harnesses link libFuzzer's main (tests/fuzz/CMakeLists.txt).
  # Line tables only (-g1): crash reports keep file and line.
  add_compile_options(-O1 -g1 -fsanitize=fuzzer-no-link,address,undefined
                      -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED COMPONENTS graph)
find_package(nlohmann_json 3 REQUIRED)
if(MACROCAL_BUILD_CLI)
  find_package(CLI11 REQUIRED)
endif()
find_package(Threads REQUIRED)
# BLAS and LAPACK (OpenBLAS as libblas.so.3/liblapack.so.3): the dense
# kernels of the supernodal selected inversion; CHOLMOD uses the same.
find_package(LAPACK REQUIRED)

# SuiteSparse 5.x on Debian ships no CMake config: find CHOLMOD directly.
find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(CHOLMOD_LIBRARY cholmod REQUIRED)
find_library(SUITESPARSECONFIG_LIBRARY suitesparseconfig REQUIRED)
# METIS (libmetis-dev), the one CHOLMOD itself uses: macrocal calls
# METIS_NodeND directly on the compressed column graph.
find_path(METIS_INCLUDE_DIR metis.h REQUIRED)
find_library(METIS_LIBRARY metis REQUIRED)
add_library(SuiteSparse::CHOLMOD INTERFACE IMPORTED)
target_include_directories(SuiteSparse::CHOLMOD SYSTEM INTERFACE ${CHOLMOD_INCLUDE_DIR} ${METIS_INCLUDE_DIR})
target_link_libraries(SuiteSparse::CHOLMOD INTERFACE ${CHOLMOD_LIBRARY} ${SUITESPARSECONFIG_LIBRARY}
                      ${METIS_LIBRARY} ${CMAKE_DL_LIBS})

# hypre (libhypre-dev, built on Open MPI): BoomerAMG for the iterative
# solver at scale. Debian ships no CMake config for it.
# Only the C API is used (its C++ bindings are skipped).
set(MPI_CXX_SKIP_MPICXX ON)
find_package(MPI REQUIRED COMPONENTS CXX)
find_path(HYPRE_INCLUDE_DIR HYPRE.h PATH_SUFFIXES hypre REQUIRED)
find_library(HYPRE_LIBRARY HYPRE REQUIRED)
add_library(HYPRE::HYPRE INTERFACE IMPORTED)
target_include_directories(HYPRE::HYPRE SYSTEM INTERFACE ${HYPRE_INCLUDE_DIR})
target_link_libraries(HYPRE::HYPRE INTERFACE ${HYPRE_LIBRARY} MPI::MPI_CXX)

# Ipopt (coinor-libipopt-dev, with MUMPS): the interior-point solver of the
# auto-calibration's quadratic program. Found through its pkg-config file.
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
# Ceres (libceres-dev): Levenberg-Marquardt for the starting positions of the
# joint localisation (core/src/localisation/start_positions.h). Found by
# hand: find_package(Ceres) runs Ceres' own FindSuiteSparse, which edits the
# project's SuiteSparse::CHOLMOD target (adds directory-local METIS::METIS).
find_path(CERES_INCLUDE_DIR ceres/ceres.h REQUIRED)
find_library(CERES_LIBRARY ceres REQUIRED)
find_library(GLOG_LIBRARY glog REQUIRED)
add_library(macrocal_ceres INTERFACE IMPORTED)
target_include_directories(macrocal_ceres SYSTEM INTERFACE ${CERES_INCLUDE_DIR})
target_link_libraries(macrocal_ceres INTERFACE ${CERES_LIBRARY} ${GLOG_LIBRARY})

include(GNUInstallDirs)
# The installed program and libraries find macrocal's own libraries beside
# them (lib/ next to bin/), wherever the tree is installed.
set(CMAKE_INSTALL_RPATH "$ORIGIN;$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")

add_subdirectory(core)
add_subdirectory(plugins)
if(MACROCAL_BUILD_CLI)
  add_subdirectory(apps)
endif()
if(MACROCAL_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
include(cmake/MacrocalInstall.cmake)

if(MACROCAL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(MACROCAL_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
# The API reference (target doc, test label "doc"), when Doxygen is found.
add_subdirectory(docs)
