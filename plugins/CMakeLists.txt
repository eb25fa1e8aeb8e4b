# One library per model family: every folder here except builtin/ becomes
# macrocal_<folder> (target macrocal::<folder>, headers installed as
# macrocal/<folder>/*.h). A new model is a new folder with its own sources
# plus one registration line in builtin/builtin_plugins.cc; nothing in core/
# or apps/ changes, and nothing here either.
#
# macrocal::plugins (builtin/) registers them all: RegisterBuiltinPlugins.
#
# Inside the build, the plugins' sources include each other as
# "ranging/tof_model.h"; users of the library (examples/, an installed tree)
# write "macrocal/ranging/tof_model.h", which resolves in the build through
# links made under the build tree's include/macrocal/.
set(MACROCAL_PLUGIN_INCLUDE_DIR ${CMAKE_CURRENT_BINARY_DIR}/include)
file(GLOB MACROCAL_PLUGIN_FAMILIES LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}
     CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
list(SORT MACROCAL_PLUGIN_FAMILIES)
set(MACROCAL_FAMILY_TARGETS)
foreach(family ${MACROCAL_PLUGIN_FAMILIES})
  if(NOT IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${family})
    continue()
  endif()
  file(MAKE_DIRECTORY ${MACROCAL_PLUGIN_INCLUDE_DIR}/macrocal)
  file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR}/${family}
       ${MACROCAL_PLUGIN_INCLUDE_DIR}/macrocal/${family} SYMBOLIC)
  install(DIRECTORY ${family}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/macrocal/${family}
          FILES_MATCHING PATTERN "*.h")
  if(family STREQUAL "builtin")
    continue()
  endif()
  file(GLOB sources CONFIGURE_DEPENDS ${family}/*.cc)
  add_library(macrocal_${family} ${sources})
  add_library(macrocal::${family} ALIAS macrocal_${family})
  list(APPEND MACROCAL_FAMILY_TARGETS macrocal_${family})
endforeach()

add_library(macrocal_plugins builtin/builtin_plugins.cc)
add_library(macrocal::plugins ALIAS macrocal_plugins)
target_link_libraries(macrocal_plugins PUBLIC ${MACROCAL_FAMILY_TARGETS})

foreach(target ${MACROCAL_FAMILY_TARGETS} macrocal_plugins)
  string(REGEX REPLACE "^macrocal_" "" export_name ${target})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${export_name}
                        VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})
  target_include_directories(${target} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}> $<BUILD_INTERFACE:${MACROCAL_PLUGIN_INCLUDE_DIR}>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_compile_options(${target} PRIVATE ${MACROCAL_WARNINGS})
  target_link_libraries(${target} PUBLIC macrocal::core)
  install(TARGETS ${target} EXPORT macrocalTargets)
endforeach()

# Everything: the core, every family and their registration.
add_library(macrocal_all INTERFACE)
add_library(macrocal::macrocal ALIAS macrocal_all)
set_target_properties(macrocal_all PROPERTIES EXPORT_NAME macrocal)
target_link_libraries(macrocal_all INTERFACE macrocal_plugins)
install(TARGETS macrocal_all EXPORT macrocalTargets)
