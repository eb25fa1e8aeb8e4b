# macrocal::core — generic calibration machinery; knows no sensor physics.
file(GLOB_RECURSE MACROCAL_CORE_SOURCES CONFIGURE_DEPENDS src/*.cc)
add_library(macrocal_core ${MACROCAL_CORE_SOURCES})
add_library(macrocal::core ALIAS macrocal_core)
target_include_directories(macrocal_core PUBLIC include PRIVATE src)
target_compile_definitions(macrocal_core PRIVATE MACROCAL_VERSION="${PROJECT_VERSION}")
target_compile_options(macrocal_core PRIVATE ${MACROCAL_WARNINGS})
target_link_libraries(macrocal_core
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE Boost::graph SuiteSparse::CHOLMOD HYPRE::HYPRE LAPACK::LAPACK
          PkgConfig::IPOPT macrocal_ceres)
