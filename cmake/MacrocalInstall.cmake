# `cmake --install`: headers under include/macrocal/ (plugins as
# macrocal/<family>/*.h), the libraries, the program, and a CMake package:
#
#   find_package(macrocal 0.1 REQUIRED)
#   target_link_libraries(app PRIVATE macrocal::macrocal)   # or macrocal::core,
#                                                           # macrocal::ranging, ...
include(CMakePackageConfigHelpers)
if(NOT BUILD_SHARED_LIBS)
  # Static libraries would carry their private dependencies (CHOLMOD, hypre,
  # Ipopt, Ceres, ...) into every consumer's link, and the package defines
  # no targets for them: only a shared build installs a CMake package.
  message(STATUS "BUILD_SHARED_LIBS=OFF: macrocal's CMake package is not installed "
                 "(static libraries serve a build tree that includes macrocal)")
  return()
endif()
set(MACROCAL_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/macrocal)
install(EXPORT macrocalTargets NAMESPACE macrocal:: DESTINATION ${MACROCAL_CMAKE_DIR})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/macrocalConfig.cmake.in
  ${PROJECT_BINARY_DIR}/macrocalConfig.cmake INSTALL_DESTINATION ${MACROCAL_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/macrocalConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/macrocalConfig.cmake
              ${PROJECT_BINARY_DIR}/macrocalConfigVersion.cmake
        DESTINATION ${MACROCAL_CMAKE_DIR})
