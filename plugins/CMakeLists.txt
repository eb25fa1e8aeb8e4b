# macrocal::plugins — one folder per model family. A new model is a new folder
# with its own sources; nothing in core/ changes.
file(GLOB_RECURSE MACROCAL_PLUGIN_SOURCES CONFIGURE_DEPENDS */*.cc)
add_library(macrocal_plugins ${MACROCAL_PLUGIN_SOURCES})
add_library(macrocal::plugins ALIAS macrocal_plugins)
target_include_directories(macrocal_plugins PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(macrocal_plugins PRIVATE ${MACROCAL_WARNINGS})
target_link_libraries(macrocal_plugins PUBLIC macrocal::core)
