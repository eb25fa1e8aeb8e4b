# macrocal::core — generic calibration machinery; knows no sensor physics.
# Its public headers (include/macrocal/*.h) include only the standard library
# and nlohmann-json; every other dependency stays private.
file(GLOB_RECURSE MACROCAL_CORE_SOURCES CONFIGURE_DEPENDS src/*.cc)
add_library(macrocal_core ${MACROCAL_CORE_SOURCES})
add_library(macrocal::core ALIAS macrocal_core)
set_target_properties(macrocal_core PROPERTIES EXPORT_NAME core
                      VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
target_include_directories(macrocal_core
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
         $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE src)
target_compile_definitions(macrocal_core PRIVATE MACROCAL_VERSION="${PROJECT_VERSION}")
target_compile_options(macrocal_core PRIVATE ${MACROCAL_WARNINGS})
# Eigen is public inside the build only (plugins and tests use it); an
# installed macrocal does not need it.
target_link_libraries(macrocal_core
  PUBLIC nlohmann_json::nlohmann_json $<BUILD_INTERFACE:Eigen3::Eigen>
  PRIVATE Boost::graph SuiteSparse::CHOLMOD HYPRE::HYPRE LAPACK::LAPACK
          PkgConfig::IPOPT macrocal_ceres)
install(TARGETS macrocal_core EXPORT macrocalTargets)
install(DIRECTORY include/macrocal DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
